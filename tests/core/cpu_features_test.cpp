// Tests for core/cpu_features: cpuid's answer agrees with the kernel's (/proc/cpuinfo), and
// the summary names what was found or why nothing was.
#include "core/cpu_features.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace skyear {
namespace {

// The first "flags" line of /proc/cpuinfo, padded with spaces; empty where there is none.
std::string KernelFlags() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("flags", 0) == 0) return " " + line.substr(line.find(':') + 1) + " ";
  return "";
}

TEST(CpuFeaturesTest, Bf16AgreesWithTheKernelsCpuFlags) {
  const std::string flags = KernelFlags();
  if (flags.empty()) GTEST_SKIP() << "no /proc/cpuinfo flags on this system";
  const char* env = std::getenv("SKYEAR_CPU_BF16");
  if (env && std::string(env) == "0") GTEST_SKIP() << "SKYEAR_CPU_BF16=0 hides bf16 in this process";
  const CpuFeatures& f = DetectCpuFeatures();
  // The kernel lists a feature only where it also saves the state the instructions use.
  EXPECT_EQ(f.avx512_bf16, flags.find(" avx512_bf16 ") != std::string::npos) << f.Bf16Summary();
  EXPECT_EQ(f.amx_bf16, flags.find(" amx_bf16 ") != std::string::npos) << f.Bf16Summary();
  EXPECT_FALSE(f.bf16_hidden_by_environment);
}

TEST(CpuFeaturesTest, SummaryNamesTheFeaturesOrWhyThereAreNone) {
  CpuFeatures f;
  EXPECT_EQ(f.Bf16Summary(), "none");
  EXPECT_FALSE(f.HasBf16Matmul());
  f.bf16_hidden_by_environment = true;
  EXPECT_EQ(f.Bf16Summary(), "none (hidden by SKYEAR_CPU_BF16=0)");
  f = CpuFeatures{};
  f.avx512_bf16 = true;
  EXPECT_EQ(f.Bf16Summary(), "avx512_bf16");
  EXPECT_TRUE(f.HasBf16Matmul());
  f.amx_bf16 = true;
  EXPECT_EQ(f.Bf16Summary(), "amx_bf16 avx512_bf16");
}

}  // namespace
}  // namespace skyear
