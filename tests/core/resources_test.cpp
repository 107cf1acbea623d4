// Tests for core/resources: the CPU clock counts this process's work but not time spent
// asleep, and the peak RSS grows by what a touched allocation adds. (CPU time is not
// compared with wall time: on a loaded machine the two clocks' granularity and accounting
// made that comparison flaky.)
#include "core/resources.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <memory>
#include <thread>

namespace skyear {
namespace {

TEST(ResourcesTest, CpuSecondsCountTheWorkDone) {
  const double cpu0 = ProcessCpuSeconds();
  volatile uint64_t x = 1;
  for (uint64_t i = 0; i < 200000000ULL; ++i) x = x * 6364136223846793005ULL + 1;
  const double cpu = ProcessCpuSeconds() - cpu0;
  EXPECT_GT(cpu, 0.01) << "200M multiply-adds take tens of milliseconds at least";
}

TEST(ResourcesTest, CpuSecondsDoNotCountSleep) {
  // A wall clock (or any clock of the machine rather than of this process) would advance by
  // the 300 ms slept; the process's CPU clock advances by microseconds. 0.1 s leaves room
  // for a slow wake-up without letting a wall clock pass.
  const double cpu0 = ProcessCpuSeconds();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_LT(ProcessCpuSeconds() - cpu0, 0.1);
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
