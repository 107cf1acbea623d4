// Tests for runtime/pose_stream: rows read from a pipe as they arrive (split anywhere across
// writes), a bad row skipped and counted while the flight goes on, a wrong header refused,
// a stalled stream returning after its timeout, and the end of the stream noticed.
#include "runtime/pose_stream.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <string>

#include "core/error.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

// A pipe whose read end the stream opens as /dev/fd/N, as skyear-onboard --pose-stream does.
struct Pipe {
  int fds[2] = {-1, -1};
  Pipe() { EXPECT_EQ(::pipe(fds), 0); }
  ~Pipe() {
    CloseWriter();
    if (fds[0] >= 0) ::close(fds[0]);
  }
  std::string path() const { return "/dev/fd/" + std::to_string(fds[0]); }
  void Write(const std::string& s) { ASSERT_EQ(::write(fds[1], s.data(), s.size()), static_cast<ssize_t>(s.size())); }
  void CloseWriter() {
    if (fds[1] >= 0) ::close(fds[1]);
    fds[1] = -1;
  }
};

std::string Row(double t, double x) { return std::to_string(t) + "," + std::to_string(x) + ",0,5,0,0,0\n"; }

TEST(PoseStreamTest, RowsSplitAcrossWritesArriveWhole) {
  Pipe pipe;
  PoseStream stream(pipe.path());
  PoseLog log = PoseLog::Streamed(pipe.path());
  pipe.Write(std::string(PoseLog::kHeader) + "\n" + Row(0, 0) + Row(0.02, 1));
  const std::string third = Row(0.04, 2);
  pipe.Write(third.substr(0, 5));  // half a row: not a row yet
  stream.ReadAvailable(&log);
  EXPECT_EQ(log.size(), 2u);
  pipe.Write(third.substr(5) + Row(0.06, 3));
  EXPECT_TRUE(stream.WaitUntilCovered(&log, 0.06, 1.0));
  EXPECT_EQ(stream.rows(), 4);
  EXPECT_NEAR(log.At(0.05).position.x(), 2.5, 1e-9);
  EXPECT_FALSE(stream.ended());
  const std::string last = Row(0.08, 4);
  pipe.Write(last.substr(0, last.size() - 1));  // a last row without its newline still counts
  pipe.CloseWriter();
  EXPECT_FALSE(stream.WaitUntilCovered(&log, 5.0, 1.0));
  EXPECT_TRUE(stream.ended());
  EXPECT_EQ(stream.rows(), 5);
}

TEST(PoseStreamTest, BadRowsAreSkippedAndCountedAndTheFlightGoesOn) {
  Pipe pipe;
  PoseStream stream(pipe.path());
  PoseLog log = PoseLog::Streamed("poses");
  pipe.Write(std::string(PoseLog::kHeader) + "\n" + Row(0, 0) + Row(0.1, 1) + "0.2,nan,0,5,0,0,0\n" + Row(0.05, 9) +
             "0.3,1,2\n" + Row(0.4, 4));
  pipe.CloseWriter();
  EXPECT_TRUE(stream.WaitUntilCovered(&log, 0.4, 1.0));
  EXPECT_EQ(stream.rows(), 3);
  EXPECT_EQ(stream.rejected_rows(), 3);  // NaN, back in time, 3 values
  EXPECT_NEAR(log.At(0.25).position.x(), 2.5, 1e-9);
}

TEST(PoseStreamTest, AWrongHeaderIsAnError) {
  Pipe pipe;
  PoseStream stream(pipe.path());
  PoseLog log = PoseLog::Streamed("poses");
  pipe.Write("time,x,y,z\n0,0,0,0\n");
  test::ExpectThrowNaming<InputError>([&] { stream.ReadAvailable(&log); },
                                      {"line 1", "expected the header 't,x,y,z,roll,pitch,yaw'", "got 'time,x,y,z'"});
}

TEST(PoseStreamTest, AStalledStreamReturnsAfterItsTimeout) {
  Pipe pipe;
  PoseStream stream(pipe.path());
  PoseLog log = PoseLog::Streamed("poses");
  pipe.Write(std::string(PoseLog::kHeader) + "\n" + Row(0, 0) + Row(0.02, 1));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(stream.WaitUntilCovered(&log, 10.0, 0.3));
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited, 0.25);
  EXPECT_LT(waited, 2.0);
  EXPECT_FALSE(stream.ended());
  EXPECT_TRUE(log.Covers(0.01));
}

TEST(PoseStreamTest, AMissingStreamIsAnErrorNamingIt) {
  test::ExpectThrowNaming<InputError>([] { PoseStream s("/nonexistent/poses.fifo"); },
                                      {"pose stream /nonexistent/poses.fifo", "cannot open"});
}

}  // namespace
}  // namespace skyear
