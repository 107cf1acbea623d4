// Equal-power crossfade (see crossfade.h).
#include "audio/crossfade.h"

#include <cmath>

namespace skyear {

void EqualPowerCrossfade(float* outgoing, const float* incoming, int64_t n) {
  for (int64_t i = 0; i < n; ++i) {
    const double a = (i + 0.5) / static_cast<double>(n);
    outgoing[i] = static_cast<float>(outgoing[i] * std::cos(a * M_PI / 2) + incoming[i] * std::sin(a * M_PI / 2));
  }
}

}  // namespace skyear
