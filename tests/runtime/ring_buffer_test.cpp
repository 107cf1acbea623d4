// Tests for runtime/ring_buffer: windows are exact across wrap-around for any write sizes,
// overwritten and future windows are refused, and one producer with one consumer thread
// always reads consistent windows.
#include "runtime/ring_buffer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "core/rng.h"

namespace skyear {
namespace {

// Sample n of channel c: a value that names both (exact in float for any n).
float Value(int c, int64_t n) { return static_cast<float>(c * 2000000 + n % 1000003); }

void WriteRange(RingBuffer& rb, int64_t from, int64_t frames) {
  std::vector<float> inter(frames * rb.channels());
  for (int64_t f = 0; f < frames; ++f)
    for (int c = 0; c < rb.channels(); ++c) inter[f * rb.channels() + c] = Value(c, from + f);
  rb.WriteInterleaved(inter.data(), frames);
}

TEST(RingBufferTest, WindowsAreExactAcrossWrapAroundForRandomWriteSizes) {
  RingBuffer rb(3, 1000);
  Rng rng(7);
  int64_t written = 0;
  for (int step = 0; step < 300; ++step) {
    const int64_t frames = 1 + static_cast<int64_t>(rng.Below(700));  // sometimes close to the capacity
    WriteRange(rb, written, frames);
    written += frames;
    ASSERT_EQ(rb.end_sample(), written);
    ASSERT_EQ(rb.begin_sample(), std::max<int64_t>(0, written - 1000));
    const int64_t length = 1 + static_cast<int64_t>(rng.Below(static_cast<uint64_t>(std::min<int64_t>(written, 1000))));
    const int64_t end = rb.begin_sample() + length +
                        static_cast<int64_t>(rng.Below(static_cast<uint64_t>(written - rb.begin_sample() - length + 1)));
    const auto w = rb.ReadWindow(end, length);
    for (int c = 0; c < 3; ++c)
      for (int64_t i = 0; i < length; i += 17) ASSERT_EQ(w[c][i], Value(c, end - length + i)) << step;
    ASSERT_EQ(w[2][length - 1], Value(2, end - 1));
  }
}

TEST(RingBufferTest, WriteLongerThanCapacityKeepsTheNewest) {
  RingBuffer rb(2, 100);
  WriteRange(rb, 0, 250);
  EXPECT_EQ(rb.begin_sample(), 150);
  const auto w = rb.ReadWindow(250, 100);
  EXPECT_EQ(w[0][0], Value(0, 150));
  EXPECT_EQ(w[1][99], Value(1, 249));
}

TEST(RingBufferTest, OverwrittenFutureAndEmptyWindowsAreRefused) {
  RingBuffer rb(1, 100);
  WriteRange(rb, 0, 150);
  EXPECT_THROW(rb.ReadWindow(149, 100), WindowUnavailable);  // starts at 49 < 50
  EXPECT_NO_THROW(rb.ReadWindow(150, 100));
  EXPECT_THROW(rb.ReadWindow(151, 10), WindowUnavailable);  // in the future
  EXPECT_THROW(rb.ReadWindow(100, 0), ConfigError);
  RingBuffer fresh(1, 100);
  WriteRange(fresh, 0, 10);
  EXPECT_THROW(fresh.ReadWindow(10, 20), WindowUnavailable);  // before the stream's start
  try {
    rb.ReadWindow(149, 100);
  } catch (const WindowUnavailable& e) {
    EXPECT_NE(std::string(e.what()).find("oldest sample held (50)"), std::string::npos) << e.what();
  }
  rb.Reset();
  EXPECT_EQ(rb.end_sample(), 0);
  EXPECT_THROW(rb.ReadWindow(1, 1), WindowUnavailable);
}

TEST(RingBufferTest, PlanarAndInterleavedWritesAgree) {
  RingBuffer a(2, 64), b(2, 64);
  std::vector<float> c0(40), c1(40);
  for (int i = 0; i < 40; ++i) c0[i] = Value(0, i), c1[i] = Value(1, i);
  a.WritePlanar({c0.data(), c1.data()}, 40);
  WriteRange(b, 0, 40);
  EXPECT_EQ(a.ReadWindow(40, 40), b.ReadWindow(40, 40));
  EXPECT_THROW(a.WritePlanar({c0.data()}, 40), ConfigError);
}

TEST(RingBufferTest, OneProducerOneConsumerReadConsistentWindows) {
  RingBuffer rb(2, 4096);
  std::atomic<bool> done{false};
  std::atomic<int64_t> reads{0};
  int64_t bad = 0;
  // The producer keeps writing (wrapping many times) until the consumer has read enough
  // windows while it runs, however the threads are scheduled; bounded for safety.
  std::thread producer([&] {
    int64_t n = 0;
    for (int i = 0; i < 2000 || (reads < 200 && i < 5000000); ++i) {
      WriteRange(rb, n, 97);
      n += 97;
    }
    done = true;
  });
  while (!done) {
    const int64_t end = rb.end_sample();
    if (end < 512) continue;
    try {
      const auto w = rb.ReadWindow(end, 512);
      for (int c = 0; c < 2; ++c)
        for (int64_t i = 0; i < 512; ++i) bad += w[c][i] != Value(c, end - 512 + i);
      ++reads;
    } catch (const WindowUnavailable&) {
      // a window may be overwritten between end_sample() and ReadWindow(); never torn
    }
  }
  producer.join();
  EXPECT_GT(reads, 0);
  EXPECT_EQ(bad, 0);
}

}  // namespace
}  // namespace skyear
