// The numerics of the Sentinel's score passes: fp32, or bf16 matrix products (LibTorch CPU
// autocast: linear and matmul in bfloat16, everything else, the statistics' quadratic forms
// included, in fp32 or fp64). Calibration chooses the precision and records it; evaluation,
// export and the runtime score with the recorded one, so D_th is applied to the numbers it
// was set on. A CPU without bf16 hardware falls back to fp32 and says so (the scores then
// differ from calibration's by the bf16 rounding: docs/calibration.md gives the measure).
#pragma once

#include <string>

#include "core/cpu_features.h"

namespace skyear {

enum class ScorePrecision { kFp32, kBf16 };

const char* ToString(ScorePrecision p);
// "fp32" | "bf16"; anything else is an InputError naming `where`.
ScorePrecision ParseScorePrecision(const std::string& text, const std::string& where);

struct PrecisionChoice {
  ScorePrecision precision = ScorePrecision::kFp32;
  std::string reason;  // one line for the log and calib.json
  bool fallback = false;  // bf16 was asked for and fp32 is used
};

// calibrate.precision (and train.precision, named by `setting`): auto (bf16 where the CPU has
// it, else fp32), fp32 or bf16 (emulated, and slow, on a CPU without it: for a threshold meant
// for a bf16 target, or a training run to be resumed on a bf16 machine).
PrecisionChoice ChoosePrecision(const std::string& requested, const CpuFeatures& cpu,
                                const std::string& setting = "calibrate.precision");
// The precision a model calibrated at `recorded` scores with on this CPU: the recorded one,
// except bf16 without the hardware, which falls back to fp32.
PrecisionChoice ChooseRuntimePrecision(ScorePrecision recorded, const CpuFeatures& cpu);

// Inside the scope, this thread's CPU ops run at `precision` (bf16: LibTorch's CPU autocast).
// Scopes nest; the state before is restored at the end.
class PrecisionScope {
 public:
  explicit PrecisionScope(ScorePrecision precision);
  ~PrecisionScope();
  PrecisionScope(const PrecisionScope&) = delete;
  PrecisionScope& operator=(const PrecisionScope&) = delete;

 private:
  bool active_ = false;
  bool previous_enabled_ = false;
  int previous_dtype_ = 0;
};

}  // namespace skyear
