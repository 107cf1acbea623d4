// CPU feature detection by cpuid (see cpu_features.h).
#include "core/cpu_features.h"

#include <cstdint>
#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

namespace skyear {

namespace {

#if defined(__x86_64__) || defined(__i386__)
uint64_t ReadXcr0() {
  uint32_t eax = 0, edx = 0;
  __asm__ volatile("xgetbv" : "=a"(eax), "=d"(edx) : "c"(0));
  return (static_cast<uint64_t>(edx) << 32) | eax;
}

CpuFeatures Probe() {
  CpuFeatures f;
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return f;
  const bool osxsave = (c >> 27) & 1u;
  if (!osxsave) return f;
  const uint64_t xcr0 = ReadXcr0();
  // The OS must save what the instructions use: SSE, AVX and the three AVX-512 states
  // (bits 1, 2, 5-7) for AVX512; the tile config and data (bits 17, 18) for AMX.
  const bool os_avx512 = (xcr0 & 0xE6) == 0xE6;
  const bool os_amx = (xcr0 & 0x60000) == 0x60000;
  if (__get_cpuid_max(0, nullptr) < 7) return f;
  __cpuid_count(7, 0, a, b, c, d);
  const bool avx512f = (b >> 16) & 1u;
  const bool amx_bf16 = (d >> 22) & 1u;
  const bool amx_tile = (d >> 24) & 1u;
  __cpuid_count(7, 1, a, b, c, d);
  const bool avx512_bf16 = (a >> 5) & 1u;
  f.avx512_bf16 = os_avx512 && avx512f && avx512_bf16;
  f.amx_bf16 = os_amx && amx_tile && amx_bf16;
  return f;
}
#else
CpuFeatures Probe() { return {}; }
#endif

CpuFeatures Detect() {
  CpuFeatures f = Probe();
  const char* env = std::getenv("SKYEAR_CPU_BF16");
  if (env && std::strcmp(env, "0") == 0 && f.HasBf16Matmul()) {
    f.avx512_bf16 = f.amx_bf16 = false;
    f.bf16_hidden_by_environment = true;
  }
  return f;
}

}  // namespace

std::string CpuFeatures::Bf16Summary() const {
  std::string s;
  if (amx_bf16) s += "amx_bf16";
  if (avx512_bf16) s += std::string(s.empty() ? "" : " ") + "avx512_bf16";
  if (s.empty()) s = bf16_hidden_by_environment ? "none (hidden by SKYEAR_CPU_BF16=0)" : "none";
  return s;
}

const CpuFeatures& DetectCpuFeatures() {
  static const CpuFeatures features = Detect();
  return features;
}

}  // namespace skyear
