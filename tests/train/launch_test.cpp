// Tests for train/launch with /bin/sh as the launched program: the torchrun environment of
// each rank, the first failure stopping the others, and signal forwarding.
#include "train/launch.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>

#include "core/error.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

bool Alive(const std::string& pid_file) {
  const int pid = std::stoi(ReadTextFile(pid_file));
  return ::kill(pid, 0) == 0;
}

TEST(LaunchTest, EveryRankGetsTheTorchrunEnvironment) {
  test::TempDir dir;
  LaunchOptions o;
  o.nproc = 3;
  o.master_port = 29577;
  Launch(o, "/bin/sh",
         {"-c", "echo \"$RANK $WORLD_SIZE $LOCAL_RANK $LOCAL_WORLD_SIZE $MASTER_ADDR $MASTER_PORT $GLOO_SOCKET_IFNAME\" > " +
                    dir.path().string() + "/env.$RANK"});
  for (int r = 0; r < 3; ++r)
    EXPECT_EQ(ReadTextFile(dir / ("env." + std::to_string(r))),
              std::to_string(r) + " 3 " + std::to_string(r) + " 3 127.0.0.1 29577 lo\n");
}

TEST(LaunchTest, FirstFailureStopsTheOthersAndIsReported) {
  test::TempDir dir;
  LaunchOptions o;
  o.nproc = 3;
  o.grace_s = 5;
  const auto start = Clock::now();
  // Rank 1 fails at once; ranks 0 and 2 would sleep for a minute.
  test::ExpectThrowNaming<Error>(
      [&] {
        Launch(o, "/bin/sh",
               {"-c", "echo $$ > " + dir.path().string() + "/pid.$RANK; [ $RANK = 1 ] && { sleep 0.3; exit 3; }; exec sleep 60"});
      },
      {"launch: rank 1 of 3 (pid ", ") exited with code 3; the other ranks were stopped"});
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 30.0) << "the sleeping ranks were not waited for";
  EXPECT_FALSE(Alive((dir / "pid.0").string()));
  EXPECT_FALSE(Alive((dir / "pid.2").string()));
}

TEST(LaunchTest, KilledRankIsNamedWithItsSignal) {
  test::TempDir dir;
  LaunchOptions o;
  o.nproc = 2;
  test::ExpectThrowNaming<Error>([&] { Launch(o, "/bin/sh", {"-c", "[ $RANK = 0 ] && kill -9 $$; exec sleep 60"}); },
                                 {"launch: rank 0 of 2", "was killed by signal 9 (Killed)"});
}

TEST(LaunchTest, TerminateIsForwardedToEveryRank) {
  test::TempDir dir;
  LaunchOptions o;
  o.nproc = 2;
  // Rank 0 sends SIGTERM to the launcher (this test process), which forwards it to both
  // ranks; sleep dies of it.
  test::ExpectThrowNaming<Error>(
      [&] {
        Launch(o, "/bin/sh",
               {"-c", "echo $$ > " + dir.path().string() + "/pid.$RANK; [ $RANK = 0 ] && { sleep 0.3; kill -TERM $PPID; }; "
                      "exec sleep 60"});
      },
      "launch: interrupted by Terminated; the signal was forwarded to every rank");
  EXPECT_FALSE(Alive((dir / "pid.0").string()));
  EXPECT_FALSE(Alive((dir / "pid.1").string()));
}

TEST(LaunchTest, OptionsAndFreePort) {
  LaunchOptions o;
  o.nproc = 0;
  test::ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, "--nproc: expected >= 1");
  o.nproc = 1;
  o.master_port = 70000;
  test::ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, "--master-port");
  const int port = FreePort("127.0.0.1");
  EXPECT_GT(port, 1023);
  EXPECT_LE(port, 65535);
}

}  // namespace
}  // namespace skyear
