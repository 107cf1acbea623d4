// Scoring precision: the choice and the autocast scope (see score_precision.h).
#include "runtime/score_precision.h"

#include <ATen/autocast_mode.h>

#include "core/error.h"

namespace skyear {

const char* ToString(ScorePrecision p) { return p == ScorePrecision::kBf16 ? "bf16" : "fp32"; }

ScorePrecision ParseScorePrecision(const std::string& text, const std::string& where) {
  if (text == "fp32") return ScorePrecision::kFp32;
  if (text == "bf16") return ScorePrecision::kBf16;
  throw InputError(where + ": precision '" + text + "', expected fp32 or bf16");
}

PrecisionChoice ChoosePrecision(const std::string& requested, const CpuFeatures& cpu, const std::string& setting) {
  const std::string hw = "CPU bf16: " + cpu.Bf16Summary();
  if (requested == "fp32") return {ScorePrecision::kFp32, "fp32 (" + setting + " fp32; " + hw + ")", false};
  if (requested == "bf16")
    return {ScorePrecision::kBf16,
            cpu.HasBf16Matmul() ? "bf16 (" + setting + " bf16; " + hw + ")"
                                : "bf16 emulated in software, slow (" + setting + " bf16; " + hw + ")",
            false};
  if (requested == "auto")
    return cpu.HasBf16Matmul() ? PrecisionChoice{ScorePrecision::kBf16, "bf16 (" + setting + " auto; " + hw + ")", false}
                               : PrecisionChoice{ScorePrecision::kFp32, "fp32 (" + setting + " auto; " + hw + ")", false};
  throw ConfigError(setting + ": '" + requested + "', expected auto, fp32 or bf16");
}

PrecisionChoice ChooseRuntimePrecision(ScorePrecision recorded, const CpuFeatures& cpu) {
  const std::string hw = "CPU bf16: " + cpu.Bf16Summary();
  if (recorded == ScorePrecision::kFp32) return {ScorePrecision::kFp32, "fp32, as calibrated (" + hw + ")", false};
  if (cpu.HasBf16Matmul()) return {ScorePrecision::kBf16, "bf16, as calibrated (" + hw + ")", false};
  return {ScorePrecision::kFp32,
          "fp32: the model was calibrated in bf16 and this CPU has no bf16 matrix products (" + hw +
              "); its scores differ from calibration's by the bf16 rounding",
          true};
}

PrecisionScope::PrecisionScope(ScorePrecision precision) {
  if (precision != ScorePrecision::kBf16) return;
  active_ = true;
  previous_enabled_ = at::autocast::is_cpu_enabled();
  previous_dtype_ = static_cast<int>(at::autocast::get_autocast_cpu_dtype());
  at::autocast::set_cpu_enabled(true);
  at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
  at::autocast::increment_nesting();
}

PrecisionScope::~PrecisionScope() {
  if (!active_) return;
  // The cast weights are cached for the outermost scope only.
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  at::autocast::set_autocast_cpu_dtype(static_cast<at::ScalarType>(previous_dtype_));
  at::autocast::set_cpu_enabled(previous_enabled_);
}

}  // namespace skyear
