// Tests for core/process_pool with /bin/sh children: at most max_running alive at once,
// failures collected without stopping the others (sweep --jobs), or stopping them
// (launch), exec failures and arguments passed without a shell.
#include "core/process_pool.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

ChildProcess Shell(const std::string& label, const std::string& script) {
  return {label, "/bin/sh", {"/bin/sh", "-c", script}, std::nullopt};
}

TEST(ProcessPoolTest, NeverRunsMoreThanMaxRunningAtOnce) {
  test::TempDir dir;
  // Each child appends "+" on start and "-" on exit to one log; O_APPEND writes of a few
  // bytes are atomic, so the log's running count is exact.
  const std::string log = (dir / "log").string();
  std::vector<ChildProcess> children;
  for (int i = 0; i < 6; ++i) children.push_back(Shell("job " + std::to_string(i), "echo + >> " + log + "; sleep 0.2; echo - >> " + log));
  ProcessPoolOptions o;
  o.max_running = 2;
  const ProcessPoolResult r = RunProcessPool(children, o);
  ASSERT_TRUE(r.all_ok());
  std::ifstream in(log);
  std::string line;
  int running = 0, peak = 0, starts = 0;
  while (std::getline(in, line)) {
    running += line == "+" ? 1 : -1;
    starts += line == "+";
    peak = std::max(peak, running);
  }
  EXPECT_EQ(starts, 6);
  EXPECT_EQ(running, 0);
  EXPECT_EQ(peak, 2);
}

TEST(ProcessPoolTest, FailuresAreCollectedAndTheOthersGoOn) {
  test::TempDir dir;
  std::vector<ChildProcess> children = {Shell("run 0", "exit 0"), Shell("run 1", "exit 4"),
                                        Shell("run 2", "touch " + (dir / "ran2").string())};
  ProcessPoolOptions o;
  o.max_running = 1;
  const ProcessPoolResult r = RunProcessPool(children, o);
  EXPECT_FALSE(r.all_ok());
  ASSERT_TRUE(r.first_failure.has_value());
  EXPECT_EQ(*r.first_failure, 1u);
  EXPECT_TRUE(r.outcomes[0].ok);
  EXPECT_EQ(r.outcomes[1].how, "exited with code 4");
  EXPECT_TRUE(r.outcomes[2].ok);
  EXPECT_TRUE(fs::exists(dir / "ran2")) << "a failure must not stop the later runs";
}

TEST(ProcessPoolTest, StopOnFailureStartsNoMoreAndStopsTheRunning) {
  test::TempDir dir;
  std::vector<ChildProcess> children = {Shell("a", "exec sleep 60"), Shell("b", "sleep 0.2; exit 2"),
                                        Shell("c", "touch " + (dir / "ranc").string())};
  ProcessPoolOptions o;
  o.max_running = 2;
  o.stop_on_failure = true;
  o.grace_s = 5;
  const ProcessPoolResult r = RunProcessPool(children, o);
  ASSERT_TRUE(r.first_failure.has_value());
  EXPECT_EQ(*r.first_failure, 1u);
  EXPECT_EQ(r.outcomes[0].how, "was killed by signal 15 (Terminated)");
  EXPECT_EQ(r.outcomes[2].pid, -1);
  EXPECT_FALSE(fs::exists(dir / "ranc"));
}

TEST(ProcessPoolTest, ArgumentsReachTheChildVerbatimWithoutAShell) {
  test::TempDir dir;
  // If a shell ever saw this argument, $(...) and backticks would create the files.
  const std::string hostile = "x $(touch " + (dir / "dollar").string() + ") `touch " + (dir / "tick").string() + "` 'q\" \n";
  const std::string out = (dir / "arg").string();
  // The script is fixed; the hostile text arrives as $1 and is only ever quoted.
  std::vector<ChildProcess> children = {
      {"printf", "/bin/sh", {"/bin/sh", "-c", "printf %s \"$1\" > " + out, "sh", hostile}, std::nullopt}};
  ASSERT_TRUE(RunProcessPool(children, {}).all_ok());
  EXPECT_EQ(ReadTextFile(out), hostile);
  EXPECT_FALSE(fs::exists(dir / "dollar"));
  EXPECT_FALSE(fs::exists(dir / "tick"));
}

TEST(ProcessPoolTest, ExecFailureIsExitCode127) {
  const ProcessPoolResult r = RunProcessPool({{"missing", "/nonexistent/program", {"program"}, std::nullopt}}, {});
  EXPECT_EQ(r.outcomes[0].how, "exited with code 127");
}

TEST(ProcessPoolTest, RejectsZeroConcurrency) {
  ProcessPoolOptions o;
  o.max_running = 0;
  test::ExpectThrowNaming<ConfigError>([&] { RunProcessPool({}, o); }, "at least 1 child at a time");
}

}  // namespace
}  // namespace skyear
