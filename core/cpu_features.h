// What the CPU can do that changes how Sky-Ear computes: today, whether matrix products in
// bfloat16 run in hardware (AVX512-BF16 or AMX-BF16), which decides the Sentinel's scoring
// precision (runtime/score_precision.h). No torch.
#pragma once

#include <string>

namespace skyear {

struct CpuFeatures {
  bool avx512_bf16 = false;  // AVX512_BF16 instructions, with the OS saving the zmm state
  bool amx_bf16 = false;     // AMX-BF16 tiles, with the OS saving the tile state
  // Set when SKYEAR_CPU_BF16=0 hid the two above (to run the fp32 path on a bf16 CPU).
  bool bf16_hidden_by_environment = false;
  bool HasBf16Matmul() const { return avx512_bf16 || amx_bf16; }
  // "avx512_bf16", "amx_bf16 avx512_bf16", or "none (SKYEAR_CPU_BF16=0)" / "none".
  std::string Bf16Summary() const;
};

// The features of the CPU this process runs on (read once, by cpuid and xgetbv).
const CpuFeatures& DetectCpuFeatures();

}  // namespace skyear
