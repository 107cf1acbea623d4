// Tests for core/parallel: every index runs once, the first error reaches the caller.
#include "core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

namespace skyear {
namespace {

TEST(ParallelForTest, EveryIndexExactlyOnce) {
  for (int threads : {1, 2, 7}) {
    std::vector<std::atomic<int>> hits(1000);
    ParallelFor(1000, threads, [&](int64_t i) { hits[i]++; });
    for (const auto& h : hits) ASSERT_EQ(h.load(), 1) << threads;
  }
}

TEST(ParallelForTest, FirstExceptionIsRethrownAndStopsTheRest) {
  std::atomic<int> ran{0};
  // Every other item sleeps a little: with instant items the other thread could finish all
  // of them while the failing one is preempted between its throw and the stop flag (seen on a
  // loaded 2-core machine), which says nothing about whether the work stops.
  EXPECT_THROW(ParallelFor(100000, 2,
                           [&](int64_t i) {
                             ++ran;
                             if (i == 10) throw std::runtime_error("file 10 is bad");
                             std::this_thread::sleep_for(std::chrono::microseconds(20));
                           }),
               std::runtime_error);
  EXPECT_LT(ran.load(), 100000) << "work stops after the error";
}

}  // namespace
}  // namespace skyear
