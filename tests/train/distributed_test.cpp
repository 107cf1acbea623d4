// Tests for train/distributed: the Communicator's bucketed all-reduce and broadcast between
// two ranks in one process, and data-parallel `skyear train --distributed` on loopback:
// 2 ranks x batch B/2 reach the weights of 1 process x batch B, a killed or resumed job ends
// with the weights of an uninterrupted one, and a killed or stuck rank makes the other
// stop with an error that names it, within a bounded time.
#include "train/distributed.h"

#include <gtest/gtest.h>
#include <torch/script.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "core/files.h"
#include "train/launch.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

DistributedEnv LoopbackEnv(int rank, int world, int port) {
  DistributedEnv env;
  env.rank = rank;
  env.world_size = world;
  env.local_rank = rank;
  env.master_addr = "127.0.0.1";
  env.master_port = port;
  env.socket_ifname = "lo";
  env.source = "test";
  return env;
}

// Runs body(communicator) as ranks 0..world-1 on threads of this process.
void OnRanks(int world, const DistributedOptions& options, const std::function<void(Communicator&)>& body) {
  const int port = FreePort("127.0.0.1");
  std::vector<std::thread> threads;
  std::vector<std::string> errors(world);
  for (int r = 0; r < world; ++r)
    threads.emplace_back([&, r] {
      try {
        Communicator c(LoopbackEnv(r, world, port), options);
        body(c);
      } catch (const std::exception& e) {
        errors[r] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  for (int r = 0; r < world; ++r) EXPECT_EQ(errors[r], "") << "rank " << r;
}

TEST(CommunicatorTest, BucketedAllReduceSumsEveryTensorInPlace) {
  DistributedOptions options;
  options.timeout_s = 30;
  options.bucket_mb = 1.0 / 1024;  // 1 KiB buckets: the 1000-float tensor gets its own, the small ones share
  std::vector<std::vector<torch::Tensor>> results(2);
  OnRanks(2, options, [&](Communicator& c) {
    const double k = c.rank() + 1;  // rank 0 holds 1x, rank 1 holds 2x
    std::vector<torch::Tensor> t = {torch::full({3, 4}, k), torch::arange(1000, torch::kFloat32) * k,
                                    torch::tensor(std::vector<double>{0.25 * k, -k}, torch::dtype(torch::kFloat64)),
                                    (torch::arange(6, torch::kFloat32).reshape({2, 3}) * k).t(),  // not contiguous
                                    torch::full({1}, 0.5 * k)};
    c.AllReduceSum(t, "test all-reduce");
    results[c.rank()] = t;
  });
  for (const auto& t : results) {
    ASSERT_EQ(t.size(), 5u);
    EXPECT_TRUE(torch::equal(t[0], torch::full({3, 4}, 3.0)));
    EXPECT_TRUE(torch::equal(t[1], torch::arange(1000, torch::kFloat32) * 3));
    EXPECT_EQ(t[2].scalar_type(), torch::kFloat64);
    EXPECT_DOUBLE_EQ(t[2][0].item<double>(), 0.75);
    EXPECT_DOUBLE_EQ(t[2][1].item<double>(), -3.0);
    EXPECT_TRUE(torch::equal(t[3], (torch::arange(6, torch::kFloat32).reshape({2, 3}) * 3).t()));
    EXPECT_FLOAT_EQ(t[4].item<float>(), 1.5f);
  }
}

TEST(CommunicatorTest, BroadcastGivesEveryRankRankZerosValues) {
  DistributedOptions options;
  options.timeout_s = 30;
  std::vector<torch::Tensor> seen(3);
  OnRanks(3, options, [&](Communicator& c) {
    auto p = torch::full({4, 5}, static_cast<float>(c.rank() + 7)).requires_grad_(true);  // a parameter
    auto b = torch::full({2}, static_cast<double>(c.rank()), torch::dtype(torch::kFloat64));
    c.Broadcast({p, b}, "test broadcast");
    c.Barrier("test barrier");
    seen[c.rank()] = torch::cat({p.detach().reshape({-1}).to(torch::kFloat64), b});
  });
  for (int r = 0; r < 3; ++r) {
    ASSERT_TRUE(seen[r].defined()) << r;
    EXPECT_DOUBLE_EQ(seen[r].sum().item<double>(), 20 * 7.0) << "rank " << r;
  }
}

TEST(CommunicatorTest, MissingRankFailsTheRendezvousWithinTheTimeout) {
  DistributedOptions options;
  options.timeout_s = 2;
  const int port = FreePort("127.0.0.1");
  test::ExpectThrowNaming<DistributedError>([&] { Communicator c(LoopbackEnv(0, 2, port), options); },
                                            {"rank 0 of 2: rendezvous at 127.0.0.1:" + std::to_string(port) + " failed"});
}

// ---- `skyear train --distributed` on loopback ------------------------------------------

class DistributedTrainTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    corpus_ = new test::TempDir();
    const auto r = test::RunCommand(test::SkyearBinary().string() + " --log-level warn synth-corpus --seconds 24 --out " +
                                    (corpus_->path() / "c").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete corpus_; }

  // The arguments of `skyear` for one rank (or the single process) of a tiny desert run.
  std::string TrainArgs(const fs::path& out, int batch, const std::string& extra) const {
    return "--threads 1 --log-level warn train --config " + (test::SourceDir() / "configs" / "default.yaml").string() +
           " --manifest " + (corpus_->path() / "c" / "manifest.csv").string() +
           " --scenario desert --model tiny --set train.samples_per_epoch=128 --set train.batch_size=" +
           std::to_string(batch) +
           " --set train.validation_samples=48 --set train.warmup_epochs=1 --set train.workers=1 --seed 5 --out " +
           out.string() + " " + extra;
  }
  std::string Launch2(const fs::path& out, const std::string& extra) const {
    return test::SkyearBinary().string() + " launch --nproc 2 -- " + TrainArgs(out, 32, "--distributed " + extra);
  }
  // A script that starts ranks 0 and 1 by hand (as a cluster would), waits for rank 0's
  // first epoch, then does `action` to the pid in $victim and waits for $survivor.
  std::string TwoRanksScript(const fs::path& out, int victim, const std::string& action, const std::string& extra) const {
    const std::string cmd = test::SkyearBinary().string() + " " + TrainArgs(out, 32, "--distributed --epochs 500 " + extra);
    const fs::path log = out.parent_path();
    EnsureDirectory(log);
    return "export MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(FreePort("127.0.0.1")) +
           " WORLD_SIZE=2 GLOO_SOCKET_IFNAME=lo\n"
           "RANK=0 LOCAL_RANK=0 " + cmd + " > " + (log / "rank0.log").string() + " 2>&1 & p0=$!\n"
           "RANK=1 LOCAL_RANK=1 " + cmd + " > " + (log / "rank1.log").string() + " 2>&1 & p1=$!\n"
           "for i in $(seq 1 6000); do [ -f " + (out / "metrics.jsonl").string() + " ] && break; sleep 0.01; done\n"
           "victim=$p" + std::to_string(victim) + " survivor=$p" + std::to_string(1 - victim) + "\n"
           "( sleep 120; kill -9 $survivor ) > /dev/null 2>&1 & watchdog=$!\n"
           "start=$(date +%s%N)\n" + action + " $victim\n"
           "wait $survivor; rc=$?\n"
           "echo survivor_rc=$rc elapsed_ms=$(( ($(date +%s%N) - start) / 1000000 ))\n"
           "kill -9 $victim $watchdog 2>/dev/null; wait $victim 2>/dev/null\n"
           "cat " + (log / ("rank" + std::to_string(1 - victim) + ".log")).string() + "\n";
  }

  test::CommandResult RunScript(const std::string& script) const {
    const fs::path file = dir_ / ("script" + std::to_string(scripts_++) + ".sh");
    WriteTextFileAtomic(file, script);
    return test::RunCommand("bash " + file.string());
  }

  static std::map<std::string, torch::Tensor> Weights(const fs::path& model) {
    auto m = torch::jit::load(model.string());
    std::map<std::string, torch::Tensor> w;
    for (const auto& p : m.named_parameters(true)) w[p.name] = p.value;
    return w;
  }
  static std::vector<nlohmann::json> Metrics(const fs::path& run) {
    std::ifstream in(run / "metrics.jsonl");
    std::vector<nlohmann::json> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
    return lines;
  }
  static int Field(const std::string& output, const std::string& key) {
    const size_t at = output.find(key + "=");
    return at == std::string::npos ? -1 : std::stoi(output.substr(at + key.size() + 1));
  }

  static test::TempDir* corpus_;
  test::TempDir dir_;
  mutable int scripts_ = 0;
};
test::TempDir* DistributedTrainTest::corpus_ = nullptr;

TEST_F(DistributedTrainTest, TwoRanksOfHalfBatchEqualOneProcessOfFullBatchAndResumeExactly) {
  const fs::path single = dir_ / "single", dist = dir_ / "dist", killed = dir_ / "killed";
  // A peak lr of 1.25e-3 (not the default 1.9e-5 of batch 32), so that AdamW's steps are far
  // above float rounding and the comparison below means something. fp32 steps: the claim is
  // equality to float rounding; in bf16 (train.precision auto on a bf16 CPU) the matrix
  // products of a half batch round differently, and after these 16 steps the weights differ by
  // up to 0.011 (measured), within bf16's rounding but not fp32's.
  const std::string run = "--epochs 4 --set train.base_lr=0.01 --set train.precision=fp32";
  auto r = test::RunCommand(test::SkyearBinary().string() + " " + TrainArgs(single, 32, run));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunCommand(Launch2(dist, run));
  ASSERT_EQ(r.exit_code, 0) << r.output;

  // Same clips, same masks, gradient of the same global mean: the weights after 16 AdamW
  // steps agree to float rounding (summation order differs), far below what training moved.
  const auto w1 = Weights(single / "last" / "model.pt"), w2 = Weights(dist / "last" / "model.pt");
  ASSERT_EQ(w1.size(), w2.size());
  double max_diff = 0, max_weight = 0;
  for (const auto& [name, t] : w1) {
    max_diff = std::max(max_diff, (t - w2.at(name)).abs().max().item<double>());
    max_weight = std::max(max_weight, t.abs().max().item<double>());
  }
  // AdamW moves each weight by about lr per step whatever the gradient's size, so tiny
  // rounding differences in small gradients show at that scale: the bound is a sixth of one
  // peak-lr step, after 16 steps.
  EXPECT_LT(max_diff, 2e-4) << "largest weight " << max_weight;
  char diff[32];
  std::snprintf(diff, sizeof diff, "%.3g", max_diff);
  RecordProperty("max_weight_difference", diff);
  const auto m1 = Metrics(single), m2 = Metrics(dist);
  ASSERT_EQ(m1.size(), 4u);
  ASSERT_EQ(m2.size(), 4u);
  for (size_t e = 0; e < 4; ++e) {
    EXPECT_NEAR(m2[e]["train_loss"].get<double>(), m1[e]["train_loss"].get<double>(), 1e-5 * m1[e]["train_loss"].get<double>());
    EXPECT_NEAR(m2[e]["val_loss"].get<double>(), m1[e]["val_loss"].get<double>(), 1e-5 * m1[e]["val_loss"].get<double>());
    EXPECT_EQ(m2[e]["step"], m1[e]["step"]);
  }
  // Rank 0 alone wrote the run folder: the same files as the single process's.
  std::set<std::string> f1, f2;
  for (const auto& e : fs::directory_iterator(single)) f1.insert(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(dist)) f2.insert(e.path().filename().string());
  EXPECT_EQ(f1, f2);

  // Stop the same distributed job (SIGTERM to the launcher) after its epoch-2 checkpoint,
  // then resume it with a fresh launch: bit-identical to the uninterrupted job.
  WriteTextFileAtomic(dir_ / "stop.sh", Launch2(killed, run) + " > " + (dir_ / "killed.log").string() +
                                            " 2>&1 & pid=$!\n"
                                            "for i in $(seq 1 6000); do grep -q '\"epoch\": 2,' " +
                                            (killed / "last" / "state.json").string() +
                                            " 2>/dev/null && break; sleep 0.01; done\n"
                                            "kill -TERM $pid; wait $pid; echo launch_rc=$?\n");
  r = test::RunCommand("bash " + (dir_ / "stop.sh").string());
  EXPECT_EQ(Field(r.output, "launch_rc"), 1) << r.output;
  ASSERT_LT(Metrics(killed).size(), 4u) << "the job was stopped before finishing";
  // What training moves in an epoch or two dwarfs the 1-vs-2-process difference above.
  const auto w_mid = Weights(killed / "last" / "model.pt");
  double moved = 0;
  for (const auto& [name, t] : w2) moved = std::max(moved, (t - w_mid.at(name)).abs().max().item<double>());
  std::snprintf(diff, sizeof diff, "%.3g", moved);
  RecordProperty("max_weight_change_last_epochs", diff);
  EXPECT_GT(moved, 20 * max_diff) << "training moved the weights by only " << moved;
  EXPECT_NE(ReadTextFile(dir_ / "killed.log").find("launch: interrupted by Terminated"), std::string::npos);
  r = test::RunCommand(Launch2(killed, run + " --resume"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto w3 = Weights(killed / "last" / "model.pt");
  for (const auto& [name, t] : w2) EXPECT_TRUE(torch::equal(t, w3.at(name))) << name;
  EXPECT_EQ(Metrics(killed).size(), 4u);
}

TEST_F(DistributedTrainTest, KilledRankMakesTheOtherStopNamingIt) {
  // Rank 1 killed: rank 0 notices the closed connection at its next collective.
  auto r = RunScript(TwoRanksScript(dir_ / "a" / "run", 1, "kill -9", "--dist-timeout 60"));
  EXPECT_EQ(Field(r.output, "survivor_rc"), 1) << r.output;
  EXPECT_LT(Field(r.output, "elapsed_ms"), 30000) << r.output;
  EXPECT_NE(r.output.find("skyear: distributed: rank 0 of 2:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rank 1 stopped, was killed or is stuck"), std::string::npos) << r.output;

  // Rank 0 (which hosts the store) killed: rank 1 says so.
  r = RunScript(TwoRanksScript(dir_ / "b" / "run", 0, "kill -9", "--dist-timeout 60"));
  EXPECT_EQ(Field(r.output, "survivor_rc"), 1) << r.output;
  EXPECT_LT(Field(r.output, "elapsed_ms"), 30000) << r.output;
  EXPECT_NE(r.output.find("skyear: distributed: rank 1 of 2:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rank 0 stopped or was killed"), std::string::npos) << r.output;
}

TEST_F(DistributedTrainTest, StuckRankMakesTheOtherStopAfterTheTimeout) {
  // SIGSTOP keeps rank 1's sockets open: only the collective timeout can end rank 0's wait.
  const auto r = RunScript(TwoRanksScript(dir_ / "a" / "run", 1, "kill -STOP", "--dist-timeout 3"));
  EXPECT_EQ(Field(r.output, "survivor_rc"), 1) << r.output;
  EXPECT_GE(Field(r.output, "elapsed_ms"), 2500) << r.output;  // not before the timeout
  EXPECT_LT(Field(r.output, "elapsed_ms"), 30000) << r.output;
  EXPECT_NE(r.output.find("rank 1 stopped, was killed or is stuck"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Timed out"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("timeout 3 s (--dist-timeout)"), std::string::npos) << r.output;
}

TEST_F(DistributedTrainTest, BatchNotDivisibleByWorldSizeAndMissingEnvironmentAreErrors) {
  auto r = test::RunCommand(test::SkyearBinary().string() + " launch --nproc 3 -- " +
                            TrainArgs(dir_ / "x", 32, "--distributed --epochs 1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("the global batch (32) must be a multiple of WORLD_SIZE (3)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("launch: rank "), std::string::npos) << r.output;
  r = test::RunCommand("env -u RANK -u WORLD_SIZE -u SLURM_PROCID " + test::SkyearBinary().string() + " " +
                       TrainArgs(dir_ / "y", 32, "--distributed --epochs 1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no RANK/WORLD_SIZE"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x"));
  EXPECT_FALSE(fs::exists(dir_ / "y"));
}

}  // namespace
}  // namespace skyear
