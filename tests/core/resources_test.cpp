// Tests for core/resources: the CPU clock counts this process's work and no more than the
// wall time it took (one thread), and the peak RSS grows by what a touched allocation adds.
#include "core/resources.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <memory>

namespace skyear {
namespace {

TEST(ResourcesTest, CpuSecondsCountTheWorkDoneAndNoMoreThanTheWallTime) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = ProcessCpuSeconds();
  volatile uint64_t x = 1;
  for (uint64_t i = 0; i < 200000000ULL; ++i) x = x * 6364136223846793005ULL + 1;
  const double cpu = ProcessCpuSeconds() - cpu0;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  EXPECT_GT(cpu, 0.01) << "200M multiply-adds take tens of milliseconds at least";
  EXPECT_LE(cpu, wall + 0.01) << "one thread cannot use more CPU than wall time";
}

TEST(ResourcesTest, PeakRssGrowsByATouchedAllocation) {
  const double before = PeakRssMib();
  EXPECT_GT(before, 1.0);
  constexpr size_t kBytes = size_t{256} << 20;  // well above anything the test ran before
  std::unique_ptr<char[]> block(new char[kBytes]);
  std::memset(block.get(), 1, kBytes);  // resident only once written
  const double after = PeakRssMib();
  EXPECT_GE(after, before + 200.0) << "256 MiB touched";
  EXPECT_LE(after, before + 300.0);
  EXPECT_EQ(block[kBytes / 2], 1);
}

}  // namespace
}  // namespace skyear
