// Tests for core/parallel: every index runs once, the first error reaches the caller.
#include "core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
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
  EXPECT_THROW(ParallelFor(100000, 2,
                           [&](int64_t i) {
                             ++ran;
                             if (i == 10) throw std::runtime_error("file 10 is bad");
                           }),
               std::runtime_error);
  EXPECT_LT(ran.load(), 100000) << "work stops after the error";
}

}  // namespace
}  // namespace skyear
