// Tests for runtime/pose_log: interpolation is exact on linear motion, angles unwrap
// across +-pi, and every malformed log (header, column count, NaN, unsorted, too short)
// or query outside the log is refused with the file and line or time named. A streamed log
// (rows appended as they arrive) interpolates as the loaded one, refuses rows going back in
// time, has no pose inside a gap, and forgets old rows.
#include "runtime/pose_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"
#include "runtime/doa.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

using test::ExpectThrowNaming;

std::filesystem::path WriteLog(const test::TempDir& dir, const std::string& body, const std::string& name = "poses.csv") {
  const auto path = dir / name;
  test::WriteBytes(path, body);
  return path;
}

const double kDeg = M_PI / 180.0;

// A flight computer set to de_DE must not read 12.5 m as 12 m (strtod would).
TEST(PoseLogTest, DecimalsAreReadTheSameUnderACommaLocale) {
  test::TempDir dir;
  const auto path = WriteLog(dir, std::string("\xEF\xBB\xBF") + PoseLog::kHeader +
                                      "\r\n0,0.5,-1.25,15.75,0.125,0,1.5\r\n2.5,12.5,1e-1,15,0,0,1.5\r\n");
  test::ScopedCommaDecimalLocale locale;
  if (!locale.available()) GTEST_SKIP() << "no comma-decimal locale (install Debian's locales for localedef)";
  const PoseLog log = PoseLog::Load(path);
  EXPECT_DOUBLE_EQ(log.t_last(), 2.5);
  const Pose p = log.At(0);
  EXPECT_DOUBLE_EQ(p.position.x(), 0.5);
  EXPECT_DOUBLE_EQ(p.position.y(), -1.25);
  EXPECT_DOUBLE_EQ(p.position.z(), 15.75);
  EXPECT_DOUBLE_EQ(p.roll, 0.125);
  EXPECT_NEAR(log.At(2.5).position.y(), 0.1, 1e-12);  // the end of the last interval: one rounding
  ExpectThrowNaming<InputError>([&] { PoseLog::Load(WriteLog(dir, std::string(PoseLog::kHeader) + "\n0,0,0,1,5,0,0,0\n", "c.csv")); },
                                {"line 2", "expected 7 values"});
}

TEST(PoseLogTest, LinearMotionIsInterpolatedExactly) {
  // x, y, z and every angle linear in t, sampled at uneven times: interpolation must
  // reproduce the motion at any time in between.
  auto truth = [](double t) {
    Pose p;
    p.t = t;
    p.position = {-500.0 + 12.5 * t, -4.0 + 0.5 * t, 15.0 - 0.1 * t};
    p.roll = 0.01 * t;
    p.pitch = -0.02 * t;
    p.yaw = 0.3 + 0.05 * t;
    return p;
  };
  std::ostringstream csv;
  csv.precision(17);
  csv << PoseLog::kHeader << "\n";
  for (double t : {0.0, 0.5, 1.7, 2.0, 4.25, 8.0, 12.0}) {
    const Pose p = truth(t);
    csv << p.t << "," << p.position.x() << "," << p.position.y() << "," << p.position.z() << "," << p.roll << ","
        << p.pitch << "," << p.yaw << "\n";
  }
  test::TempDir dir;
  const PoseLog log = PoseLog::Load(WriteLog(dir, csv.str()));
  EXPECT_EQ(log.size(), 7u);
  EXPECT_EQ(log.t_first(), 0.0);
  EXPECT_EQ(log.t_last(), 12.0);
  Rng rng(1);
  for (int i = 0; i < 200; ++i) {
    const double t = i == 0 ? 0.0 : i == 1 ? 12.0 : rng.Uniform(0.0, 12.0);
    const Pose got = log.At(t), want = truth(t);
    EXPECT_EQ(got.t, t);
    EXPECT_LT((got.position - want.position).norm(), 1e-9) << "t = " << t;
    EXPECT_NEAR(got.roll, want.roll, 1e-12);
    EXPECT_NEAR(got.pitch, want.pitch, 1e-12);
    EXPECT_NEAR(got.yaw, want.yaw, 1e-12);
    EXPECT_LT((got.BodyToWorld() - BodyToWorld(want.roll, want.pitch, want.yaw)).norm(), 1e-12);
  }
  EXPECT_NO_THROW(log.CoversAudio(12.0));
  EXPECT_NO_THROW(log.CoversAudio(11.0));
}

TEST(PoseLogTest, AnglesUnwrapAcrossPi) {
  // Yaw from +179 to -179 degrees turns 2 degrees through 180, not 358 through 0; roll
  // the other way round; pitch written already unwrapped (181 degrees) is the same angle.
  test::TempDir dir;
  std::ostringstream csv;
  csv.precision(17);
  csv << PoseLog::kHeader << "\n"
      << "0,0,0,10," << -179 * kDeg << ",0," << 179 * kDeg << "\n"
      << "1,0,0,10," << 179 * kDeg << "," << 2 * kDeg << "," << -179 * kDeg << "\n"
      << "2,0,0,10," << 177 * kDeg << "," << 0 * kDeg << "," << 181 * kDeg << "\n";
  const PoseLog log = PoseLog::Load(WriteLog(dir, csv.str()));
  EXPECT_NEAR(log.At(0.25).yaw, 179.5 * kDeg, 1e-12);
  EXPECT_NEAR(std::abs(log.At(0.5).yaw), M_PI, 1e-12) << "through 180 degrees";
  EXPECT_NEAR(log.At(0.75).yaw, -179.5 * kDeg, 1e-12) << "wrapped back into (-pi, pi]";
  EXPECT_NEAR(log.At(0.25).roll, -179.5 * kDeg, 1e-12);
  EXPECT_NEAR(log.At(0.75).roll, 179.5 * kDeg, 1e-12);
  EXPECT_NEAR(log.At(0.5).pitch, 1 * kDeg, 1e-12);
  // From -179 to +181 (= -179): no turn at all.
  EXPECT_NEAR(log.At(1.5).yaw, -179 * kDeg, 1e-12);
  EXPECT_NEAR(log.At(1.5).roll, 178 * kDeg, 1e-12);
  for (double t = 0; t <= 2; t += 0.01) {
    const Pose p = log.At(t);
    for (double a : {p.roll, p.pitch, p.yaw}) {
      EXPECT_GT(a, -M_PI);
      EXPECT_LE(a, M_PI);
    }
  }
  // The attitude matrix turns continuously: 0.01 s apart, at most a fraction of a degree.
  for (double t = 0; t < 2; t += 0.01) {
    const Eigen::Matrix3d a = log.At(t).BodyToWorld(), b = log.At(t + 0.01).BodyToWorld();
    EXPECT_LT((a - b).norm(), 0.01) << "t = " << t;
  }
}

TEST(PoseLogTest, CrlfLinesAndBlankLinesAreAccepted) {
  test::TempDir dir;
  const PoseLog log = PoseLog::Load(WriteLog(dir, "t,x,y,z,roll,pitch,yaw\r\n0,1,2,3,0,0,0\r\n\r\n 2 , 3,4,5,0,0,0\r\n\n"));
  EXPECT_EQ(log.size(), 2u);
  EXPECT_LT((log.At(1.0).position - Eigen::Vector3d(2, 3, 4)).norm(), 1e-12);
}

TEST(PoseLogTest, MalformedLogsAreRefusedNamingFileAndLine) {
  test::TempDir dir;
  const std::string header = "t,x,y,z,roll,pitch,yaw\n";
  auto load = [&](const std::string& body) { return [&dir, body] { PoseLog::Load(WriteLog(dir, body, "bad.csv")); }; };
  ExpectThrowNaming<InputError>(load("t,x,y,z,yaw,pitch,roll\n0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n"),
                                {"bad.csv", "line 1", "expected the header 't,x,y,z,roll,pitch,yaw'"});
  ExpectThrowNaming<InputError>(load("time,x,y,z,roll,pitch,yaw\n"), {"bad.csv", "line 1", "header"});
  ExpectThrowNaming<InputError>(load(""), {"bad.csv", "empty"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,0,0,0\n1,0,0,0,0,0\n"), {"bad.csv", "line 3", "expected 7 values", "got 6"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,0,0,0\n1,0,0,0,0,0,0,\n"), {"line 3", "got 8"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,0,0,0\n1,0,0,nan,0,0,0\n"),
                                {"bad.csv", "line 3", "column 4 (z)", "finite", "'nan'"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,0,0,0\n1,0,0,0,0,0,inf\n"), {"line 3", "column 7 (yaw)", "finite"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,-inf,0,0\n1,0,0,0,0,0,0\n"), {"line 2", "column 5 (roll)"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,0,0,0\n1,0,0,0,0,1.5e,0\n"),
                                {"line 3", "column 6 (pitch)", "expected a number", "'1.5e'"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,0,0,0\n1,0,,0,0,0,0\n"), {"line 3", "column 3 (y)"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,0,0,0\n2,0,0,0,0,0,0\n1,0,0,0,0,0,0\n"),
                                {"bad.csv", "line 4", "t = 1", "t = 2", "increase strictly"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,0,0,0\n\n0,1,0,0,0,0,0\n"), {"line 4", "increase strictly"});
  ExpectThrowNaming<InputError>(load(header + "0,0,0,0,0,0,0\n"), {"bad.csv", "at least 2 poses", "got 1"});
  ExpectThrowNaming<InputError>(load(header), {"bad.csv", "at least 2 poses", "got 0"});
  ExpectThrowNaming<InputError>([&] { PoseLog::Load(dir / "missing.csv"); }, {"missing.csv", "cannot open"});
}

TEST(PoseLogTest, TimesOutsideTheLogAreRefused) {
  test::TempDir dir;
  const PoseLog log = PoseLog::Load(WriteLog(dir, "t,x,y,z,roll,pitch,yaw\n0.5,0,0,0,0,0,0\n10,1,0,0,0,0,0\n", "flight.csv"));
  ExpectThrowNaming<InputError>([&] { log.At(10.5); }, {"flight.csv", "t = 10.5", "[0.5, 10] s"});
  ExpectThrowNaming<InputError>([&] { log.At(0.2); }, {"flight.csv", "t = 0.2"});
  ExpectThrowNaming<InputError>([&] { log.At(std::nan("")); }, {"flight.csv", "no pose"});
  EXPECT_NO_THROW(log.At(10.0 + 1e-7)) << "a rounding error at the end is not a gap";
  const PoseLog from_zero = PoseLog::Load(WriteLog(dir, "t,x,y,z,roll,pitch,yaw\n0,0,0,0,0,0,0\n10,1,0,0,0,0,0\n"));
  ExpectThrowNaming<InputError>([&] { from_zero.CoversAudio(12.0); },
                                {"pose log", "poses.csv", "ends at 10 s but the audio lasts 12 s"});
  EXPECT_NO_THROW(from_zero.CoversAudio(10.0));
  ExpectThrowNaming<InputError>([&] { from_zero.CoversAudio(10.5); }, {"ends at 10 s but the audio lasts 10.5 s"});
  ExpectThrowNaming<InputError>([&] { log.CoversAudio(5.0); }, {"flight.csv", "starts at 0.5 s"});
}

// A 50 Hz log whose last row is 20 ms before the audio's end (as loggers stop) is accepted
// with its last pose held; three intervals short is a gap; a sparse log holds 0.25 s at most.
TEST(PoseLogTest, EndPosesAreHeldForTwoPoseIntervals) {
  std::vector<Pose> poses;
  for (int i = 0; i <= 1599; ++i) {  // t = 0 ... 31.98 s at 50 Hz, moving along x at 5 m/s
    Pose p;
    p.t = i * 0.02;
    p.position = Eigen::Vector3d(5.0 * p.t, 0, 10);
    p.yaw = 0.1;
    poses.push_back(p);
  }
  const PoseLog log = PoseLog::FromPoses(poses, "flight");
  EXPECT_NEAR(log.hold_seconds(), 0.04, 1e-5);
  EXPECT_NEAR(log.CoversAudio(32.0), 0.02, 1e-9);  // the audio's last 20 ms get the last pose
  EXPECT_DOUBLE_EQ(log.CoversAudio(31.98), 0.0);
  const Pose end = log.At(32.0);
  EXPECT_DOUBLE_EQ(end.t, 32.0);
  EXPECT_NEAR(end.position.x(), 5.0 * 31.98, 1e-9) << "held, not extrapolated";
  EXPECT_NEAR(end.yaw, 0.1, 1e-12);
  ExpectThrowNaming<InputError>([&] { log.CoversAudio(32.04); }, {"flight", "ends at 31.98 s but the audio lasts 32.04 s",
                                                                  "held for 0.04 s at most"});
  ExpectThrowNaming<InputError>([&] { log.At(32.03); }, {"flight", "t = 32.03"});
  // Starting 20 ms late is the same at the other end.
  const PoseLog late = PoseLog::FromPoses(std::vector<Pose>(poses.begin() + 1, poses.end()), "late");
  EXPECT_NEAR(late.CoversAudio(31.98), 0.02, 1e-9);
  EXPECT_NEAR(late.At(0.0).position.x(), 5.0 * 0.02, 1e-9);
  // One late row does not widen the hold (the median interval), and 2 rows 10 s apart hold 0.25 s.
  std::vector<Pose> gappy = poses;
  gappy.back().t = 40.0;
  EXPECT_NEAR(PoseLog::FromPoses(gappy, "gappy").hold_seconds(), 0.04, 1e-5);
  const PoseLog sparse = PoseLog::FromPoses({poses.front(), poses.back()}, "sparse");
  EXPECT_NEAR(sparse.hold_seconds(), 0.25, 1e-5);
  EXPECT_NO_THROW(sparse.CoversAudio(32.2));
  EXPECT_THROW(sparse.CoversAudio(32.3), InputError);
}

TEST(PoseLogTest, PosesFromMemoryAreValidatedByIndex) {
  std::vector<Pose> poses(3);
  for (int i = 0; i < 3; ++i) poses[i].t = i;
  EXPECT_EQ(PoseLog::FromPoses(poses, "simulator").size(), 3u);
  auto unsorted = poses;
  unsorted[2].t = 0.5;
  ExpectThrowNaming<InputError>([&] { PoseLog::FromPoses(unsorted, "simulator"); }, {"simulator", "poses[2]", "increase"});
  auto nan = poses;
  nan[1].pitch = std::nan("");
  ExpectThrowNaming<InputError>([&] { PoseLog::FromPoses(nan, "simulator"); }, {"poses[1]", "column 6 (pitch)"});
  ExpectThrowNaming<InputError>([&] { PoseLog::FromPoses({poses[0]}); }, {"at least 2"});
}

Pose MakePose(double t, double x, double yaw = 0) {
  Pose p;
  p.t = t;
  p.position = {x, 2 * x, 5};
  p.yaw = yaw;
  return p;
}

TEST(PoseLogTest, AStreamedLogInterpolatesAsTheLoadedOne) {
  std::vector<Pose> rows;
  for (int i = 0; i <= 50; ++i) rows.push_back(MakePose(0.02 * i, 0.1 * i, std::remainder(3.0 + 0.05 * i, 2 * M_PI)));
  const PoseLog whole = PoseLog::FromPoses(rows, "whole");
  PoseLog streamed = PoseLog::Streamed("stream");
  EXPECT_FALSE(streamed.Covers(0.0));
  ExpectThrowNaming<InputError>([&] { streamed.At(0.0); }, {"stream", "0 row(s) so far"});
  for (size_t i = 0; i < rows.size(); ++i) streamed.Append(rows[i], "line " + std::to_string(i + 2));
  EXPECT_DOUBLE_EQ(streamed.hold_seconds(), whole.hold_seconds());
  for (double t : {0.0, 0.013, 0.5, 0.777, 1.0, 1.03}) {
    const Pose a = whole.At(t), b = streamed.At(t);
    EXPECT_NEAR((a.position - b.position).norm(), 0, 1e-12) << t;
    EXPECT_NEAR(a.yaw, b.yaw, 1e-12) << t;  // unwrapped across pi as the loaded log is
  }
}

TEST(PoseLogTest, AStreamRowGoingBackInTimeIsRefusedAndTheLogIsUnchanged) {
  PoseLog log = PoseLog::Streamed("fifo");
  log.Append(MakePose(0, 0), "line 2");
  log.Append(MakePose(0.1, 1), "line 3");
  ExpectThrowNaming<InputError>([&] { log.Append(MakePose(0.05, 2), "line 4"); },
                                {"pose log fifo: line 4", "does not come after the previous row's t = 0.1"});
  ExpectThrowNaming<InputError>([&] { log.Append(MakePose(NAN, 2), "line 5"); }, {"line 5", "column 1 (t)"});
  EXPECT_EQ(log.size(), 2u);
  log.Append(MakePose(0.2, 2), "line 6");
  EXPECT_NEAR(log.At(0.15).position.x(), 1.5, 1e-12);
}

TEST(PoseLogTest, AGapLongerThanTheLimitHasNoPose) {
  PoseLog log = PoseLog::Streamed("fifo");
  for (double t : {0.0, 0.1, 0.2, 3.0, 3.1}) log.Append(MakePose(t, t), "row");
  EXPECT_TRUE(log.Covers(1.5));  // unlimited by default, as a log file
  log.set_max_gap_seconds(1.0);
  EXPECT_TRUE(log.Covers(0.15));
  EXPECT_FALSE(log.Covers(1.5));
  EXPECT_TRUE(log.Covers(3.05));
  ExpectThrowNaming<InputError>([&] { log.At(1.5); }, {"no pose at t = 1.5", "gap between rows longer than 1 s"});
}

TEST(PoseLogTest, DroppingOldRowsKeepsTheRowBeforeTheCutAndMemoryFlat) {
  PoseLog log = PoseLog::Streamed("fifo");
  size_t most = 0;
  for (int i = 0; i < 50 * 600; ++i) {  // ten minutes at 50 Hz
    log.Append(MakePose(0.02 * i, 0.02 * i), "row");
    if (i % 50 == 0) log.DropBefore(0.02 * i - 9.0);
    most = std::max(most, log.size());
  }
  EXPECT_LE(most, 2u * (9u * 50u + 2u) + 256u);  // in batches: within twice what is needed, plus one batch
  const double t = log.t_last() - 9.0;
  EXPECT_LE(log.t_first(), t);
  EXPECT_NEAR(log.At(t).position.x(), t, 1e-9);
  for (int i = 0; i < 1000; ++i) log.Append(MakePose(log.t_last() + 0.02, 0), "row");
  log.DropBefore(1e9);
  EXPECT_EQ(log.size(), 2u);  // never fewer than 2 rows
}

}  // namespace
}  // namespace skyear
