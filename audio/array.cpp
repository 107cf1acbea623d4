// Array config validation (see array.h).
#include "audio/array.h"

#include <cmath>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void ArrayConfig::Validate() const {
  RequirePositive(sample_rate, "array.sample_rate");
  RequirePositive(speed_of_sound, "array.speed_of_sound");
  if (mics.size() < 2) throw ConfigError("array.mics: expected at least 2 microphones, got " + std::to_string(mics.size()));
  for (size_t i = 0; i < mics.size(); ++i)
    for (size_t j = i + 1; j < mics.size(); ++j) {
      const double d = std::hypot(mics[i][0] - mics[j][0], mics[i][1] - mics[j][1], mics[i][2] - mics[j][2]);
      if (d < 1e-6)
        throw ConfigError("array.mics: microphones " + std::to_string(i) + " and " + std::to_string(j) +
                          " are at the same position");
    }
}

}  // namespace skyear
