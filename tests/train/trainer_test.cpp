// Tests for train/trainer through the `skyear train` program: a run killed with SIGKILL and
// resumed ends with the same weights as an uninterrupted run; bad input fails clearly and
// never replaces a good checkpoint.
#include "train/trainer.h"

#include <gtest/gtest.h>
#include <torch/script.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

class TrainerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    corpus_ = new test::TempDir();
    const auto r = test::RunCommand(test::SkyearBinary().string() + " --log-level warn synth-corpus --seconds 24 --out " +
                                    (corpus_->path() / "c").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete corpus_; }

  std::string Train(const fs::path& out, const std::string& extra, const std::string& scenario = "desert") const {
    return test::SkyearBinary().string() + " --threads 1 --log-level warn train --config " +
           (test::SourceDir() / "configs" / "default.yaml").string() + " --manifest " +
           (corpus_->path() / "c" / "manifest.csv").string() +
           " --scenario " + scenario + " --model tiny --set train.samples_per_epoch=128 --set train.batch_size=32"
           " --set train.validation_samples=32 --set train.warmup_epochs=1 --set train.workers=1 --seed 5 --out " +
           out.string() + " " + extra;
  }

  static std::map<std::string, torch::Tensor> Weights(const fs::path& model) {
    auto m = torch::jit::load(model.string());
    std::map<std::string, torch::Tensor> w;
    for (const auto& p : m.named_parameters(true)) w[p.name] = p.value;
    return w;
  }

  static test::TempDir* corpus_;
  test::TempDir dir_;
};
test::TempDir* TrainerTest::corpus_ = nullptr;

TEST_F(TrainerTest, KilledAndResumedRunEqualsUninterruptedRun) {
  const fs::path a = dir_ / "a", b = dir_ / "b";
  auto r = test::RunCommand(Train(a, "--epochs 6"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Start the same run, SIGKILL it once the epoch-2 checkpoint exists, then resume.
  WriteTextFileAtomic(dir_ / "kill.sh", Train(b, "--epochs 6") + " & pid=$!\n"
                      "for i in $(seq 1 3000); do grep -q '\"epoch\": 2,' " + (b / "last" / "state.json").string() +
                      " 2>/dev/null && break; sleep 0.01; done\nkill -9 $pid; wait $pid; echo killed=$?\n");
  r = test::RunCommand("bash " + (dir_ / "kill.sh").string());
  ASSERT_NE(r.output.find("killed=137"), std::string::npos) << "the run was killed before finishing: " << r.output;
  r = test::RunCommand(Train(b, "--epochs 6 --resume"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto wa = Weights(a / "last" / "model.pt"), wb = Weights(b / "last" / "model.pt");
  ASSERT_EQ(wa.size(), wb.size());
  for (const auto& [name, t] : wa) EXPECT_TRUE(torch::equal(t, wb.at(name))) << name;
  std::ifstream ma(a / "metrics.jsonl"), mb(b / "metrics.jsonl");
  std::string la((std::istreambuf_iterator<char>(ma)), {}), lb((std::istreambuf_iterator<char>(mb)), {});
  EXPECT_EQ(std::count(la.begin(), la.end(), '\n'), 6);
  EXPECT_EQ(std::count(lb.begin(), lb.end(), '\n'), 6);
}

// train.foreground: the run says it denoises, records the options, resumes to the same
// weights, and learns something else than the plain run of the same seed.
TEST_F(TrainerTest, DenoisingRunRecordsItsForegroundAndResumesExactly) {
  const std::string fg = "--set train.foreground.probability=0.5 ";
  const fs::path a = dir_ / "a", b = dir_ / "b", plain = dir_ / "plain";
  auto r = test::RunCommand(Train(a, fg + "--epochs 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("denoising: synthetic foreground in 50% of clips at -10..10 dB"), std::string::npos) << r.output;
  r = test::RunCommand(Train(b, fg + "--epochs 1"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunCommand(Train(b, fg + "--epochs 2 --resume"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto wa = Weights(a / "last" / "model.pt"), wb = Weights(b / "last" / "model.pt");
  for (const auto& [name, t] : wa) EXPECT_TRUE(torch::equal(t, wb.at(name))) << name;
  r = test::RunCommand(Train(plain, "--epochs 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto wp = Weights(plain / "last" / "model.pt");
  EXPECT_FALSE(torch::equal(wa.at("decoder_pred_weight"), wp.at("decoder_pred_weight")));
  std::ifstream config(a / "config.yaml");
  const std::string yaml((std::istreambuf_iterator<char>(config)), {});
  EXPECT_NE(yaml.find("probability: 0.5"), std::string::npos) << yaml;
  r = test::RunCommand(Train(dir_ / "bad", "--epochs 1 --set train.foreground.band_max_hz=9000"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("train.foreground.band_max_hz"), std::string::npos) << r.output;
}

TEST_F(TrainerTest, BadInputFailsClearlyAndKeepsTheGoodCheckpoint) {
  const fs::path a = dir_ / "a";
  auto r = test::RunCommand(Train(a, "--epochs 1"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string good_state = ReadTextFile(a / "last" / "state.json");

  r = test::RunCommand(Train(dir_ / "x", "--mask-ratio 1.0"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("model.mask_ratio: expected 0 <= rho < 1"), std::string::npos) << r.output;

  r = test::RunCommand(Train(a, "--epochs 2"));  // existing checkpoint without --resume
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("pass --resume"), std::string::npos) << r.output;

  r = test::RunCommand(Train(a, "--epochs 2 --resume --set model.embed_dim=64"));  // foreign checkpoint
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("checkpoint of another run"), std::string::npos) << r.output;
  EXPECT_EQ(ReadTextFile(a / "last" / "state.json"), good_state);

  WriteTextFileAtomic(dir_ / "corrupt" / "last" / "state.json", "{\"format\": \"skyear-checkpoint-1\", \"epo");
  r = test::RunCommand(Train(dir_ / "corrupt", "--epochs 2 --resume"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("corrupt checkpoint state"), std::string::npos) << r.output;

  // A good state with a broken model archive.
  fs::create_directories(dir_ / "broken");
  fs::copy(a / "last", dir_ / "broken" / "last");
  WriteTextFileAtomic(dir_ / "broken" / "last" / "model.pt", "not a zip archive");
  r = test::RunCommand(Train(dir_ / "broken", "--epochs 2 --resume"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("model.pt: not a readable TorchScript archive"), std::string::npos) << r.output;

  r = test::RunCommand(Train(dir_ / "y", "--epochs 1", "arctic"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no scenario file"), std::string::npos) << r.output;
}

// Past the file size limit LibTorch's save threw c10::Error: an abort, and best.tmp/ was left.
TEST_F(TrainerTest, ACheckpointPastTheFileSizeLimitFailsCleanly) {
  const fs::path out = dir_ / "limited";
  const auto r = test::RunCommand("ulimit -f 32; exec " + Train(out, "--epochs 1"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot write the checkpoint (disk full or file size limit?)"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("terminate called"), std::string::npos) << r.output;
  for (const char* left : {"best.tmp", "last.tmp", "best", "last"}) EXPECT_FALSE(fs::exists(out / left)) << left;
}

TEST_F(TrainerTest, ScenarioWithoutAmbienceAndEmptyCorpusAreErrors) {
  // A corpus with UAV recordings only.
  std::ifstream in(corpus_->path() / "c" / "manifest.csv");
  std::string line, uav_only;
  std::getline(in, line);
  uav_only = line + "\n";
  while (std::getline(in, line))
    if (line.find(",uav,") != std::string::npos) uav_only += line + "\n";
  WriteTextFileAtomic(corpus_->path() / "c" / "uav_only.csv", uav_only);
  std::string cmd = Train(dir_ / "z", "--epochs 1");
  const std::string manifest = (corpus_->path() / "c" / "manifest.csv").string();
  auto r = test::RunCommand(cmd.replace(cmd.find(manifest), manifest.size(), (corpus_->path() / "c" / "uav_only.csv").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no ambience recordings for scenario 'desert'"), std::string::npos) << r.output;

  WriteTextFileAtomic(corpus_->path() / "c" / "empty.csv", "file,role,scenario,source,licence\n");
  cmd = Train(dir_ / "z", "--epochs 1");
  r = test::RunCommand(cmd.replace(cmd.find(manifest), manifest.size(), (corpus_->path() / "c" / "empty.csv").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("manifest lists no files"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "z" / "last"));
}

TEST_F(TrainerTest, FineTunedRunStartsFromItsParentRecordsItAndResumesExactly) {
  const fs::path parent = dir_ / "parent", a = dir_ / "ft_a", b = dir_ / "ft_b";
  auto r = test::RunCommand(Train(parent, "--epochs 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Fine-tune (here on the same corpus: the mechanism, not a new airframe).
  r = test::RunCommand(Train(a, "--epochs 1 --init-from " + parent.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto state = nlohmann::json::parse(ReadTextFile(a / "last" / "state.json"));
  EXPECT_EQ(state["parent_run"], fs::absolute(parent / "best").lexically_normal().string());
  const auto parent_state = nlohmann::json::parse(ReadTextFile(parent / "best" / "state.json"));
  EXPECT_EQ(state["parent_config_hash"], parent_state["config_hash"]);
  EXPECT_EQ(state["norm_mean"], parent_state["norm_mean"]) << "the parent's input normalisation is kept";
  EXPECT_EQ(state["norm_std"], parent_state["norm_std"]);
  // One epoch from the parent's weights starts lower than one from scratch: the weights came along.
  const auto scratch_dir = dir_ / "scratch";
  r = test::RunCommand(Train(scratch_dir, "--epochs 1"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto scratch = nlohmann::json::parse(ReadTextFile(scratch_dir / "last" / "state.json"));
  EXPECT_LT(state["history"][0]["train_loss"].get<double>(), scratch["history"][0]["train_loss"].get<double>());

  // Resume: 3 epochs in one go equal 1 + resume to 3, bit for bit.
  r = test::RunCommand(Train(b, "--epochs 3 --init-from " + parent.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunCommand(Train(a, "--epochs 3 --resume --init-from " + parent.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto wa = Weights(a / "last" / "model.pt"), wb = Weights(b / "last" / "model.pt");
  for (const auto& [name, t] : wa) EXPECT_TRUE(torch::equal(t, wb.at(name))) << name;
}

// train.precision bf16 (CPU autocast of the forward pass, fp32 weights and AdamW state) against
// fp32, the same seed and data: the loss curves agree and so do the window AUCs of the two
// models under one fixed scoring. Measured here (tiny, 6 epochs of 8 steps, synthetic corpus,
// seed 5): training losses within 0.03% per epoch, validation losses (fp32) equal to 4
// decimals, the same window AUC (0.981); the bounds below are 2% and 0.05. Each precision resumes exactly within itself, and a resume in the other
// precision is refused.
TEST_F(TrainerTest, Bf16StepsTrackTheFp32RunAndRecordTheirPrecision) {
  const fs::path f = dir_ / "fp32", b = dir_ / "bf16", bb = dir_ / "bf16_resumed";
  const std::string more = "--set train.samples_per_epoch=256 --epochs 6 ";
  auto r = test::RunCommand(Train(f, more + "--set train.precision=fp32"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunCommand(Train(b, more + "--set train.precision=bf16"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto sf = nlohmann::json::parse(ReadTextFile(f / "last" / "state.json"));
  const auto sb = nlohmann::json::parse(ReadTextFile(b / "last" / "state.json"));
  EXPECT_EQ(sf["precision"], "fp32");
  EXPECT_EQ(sb["precision"], "bf16");
  ASSERT_EQ(sf["history"].size(), 6u);
  ASSERT_EQ(sb["history"].size(), 6u);
  for (size_t e = 0; e < 6; ++e)
    for (const char* key : {"train_loss", "val_loss"}) {
      const double lf = sf["history"][e][key], lb = sb["history"][e][key];
      EXPECT_NEAR(lb, lf, 0.02 * lf) << key << " at epoch " << e + 1;
    }
  // The bf16 run learned as much: its last validation loss is below its first as the fp32 one's is.
  EXPECT_LT(sb["history"][5]["val_loss"].get<double>(), sb["history"][0]["val_loss"].get<double>());
  // The step loop's share of each epoch is recorded.
  EXPECT_GT(sb["history"][5]["step_seconds"].get<double>(), 0.0);
  EXPECT_LE(sb["history"][5]["step_seconds"].get<double>(), sb["history"][5]["seconds"].get<double>());

  // Exact resume within bf16 (the first leg is the warm-up epoch, whose learning rates do not
  // depend on the planned length); the other precision is refused with the setting to use.
  const std::string half = "--set train.samples_per_epoch=256 --set train.precision=bf16 ";
  r = test::RunCommand(Train(bb, half + "--epochs 1"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunCommand(Train(bb, "--set train.samples_per_epoch=256 --set train.precision=fp32 --epochs 6 --resume"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("train.precision=bf16"), std::string::npos) << r.output;
  r = test::RunCommand(Train(bb, half + "--epochs 6 --resume"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto wb = Weights(b / "last" / "model.pt"), wr = Weights(bb / "last" / "model.pt");
  for (const auto& [name, t] : wb) EXPECT_TRUE(torch::equal(t, wr.at(name))) << name;

  // Window AUC of each model on the same small calibration set, one fixed scoring in fp32, so
  // only the training numerics differ.
  auto auc = [&](const fs::path& run) {
    const auto c = test::RunCommand(test::SkyearBinary().string() + " --threads 1 --log-level warn calibrate --checkpoint " +
                                    run.string() + " --config " + (test::SourceDir() / "configs" / "default.yaml").string() +
                                    " --manifest " + (corpus_->path() / "c" / "manifest.csv").string() +
                                    " --set calibrate.victims_per_height=4 --set calibrate.victim_free=8 --set calibrate.snr_db=[]"
                                    " --set calibrate.score_modes=[complementary] --set calibrate.score_spaces=[normalized]"
                                    " --set calibrate.score_norms=[raw] --set calibrate.precision=fp32");
    EXPECT_EQ(c.exit_code, 0) << c.output;
    return nlohmann::json::parse(ReadTextFile(run / "calib.json"))["auc"].get<double>();
  };
  const double af = auc(f), ab = auc(b);
  EXPECT_GE(af, 0.8) << "the fp32 tiny model should separate victim windows";
  EXPECT_NEAR(ab, af, 0.05);
}

TEST_F(TrainerTest, InitFromRefusesAnotherFrontendPatchGridOrArchitecture) {
  const fs::path parent = dir_ / "parent";
  auto r = test::RunCommand(Train(parent, "--epochs 1"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunCommand(Train(dir_ / "x", "--epochs 1 --init-from " + parent.string() + " --set frontend.mel.n_mels=32"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--init-from " + parent.string() + ": the run was trained with another frontend"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("n_mels"), std::string::npos) << r.output;
  r = test::RunCommand(Train(dir_ / "y", "--epochs 1 --init-from " + parent.string() + " --set patch.size=16"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("patch.size 8, this run's is 16 (another patch grid)"), std::string::npos) << r.output;
  r = test::RunCommand(Train(dir_ / "z", "--epochs 1 --init-from " + parent.string() + " --set model.embed_dim=64"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("has another architecture"), std::string::npos) << r.output;
  // Another target is another task for the decoder: said as such, with the setting to use.
  r = test::RunCommand(Train(dir_ / "w", "--epochs 1 --init-from " + parent.string() + " --set model.norm_pix_loss=true"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("predicts pixel targets (model.norm_pix_loss false)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--set model.norm_pix_loss=false"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "w" / "last"));
  EXPECT_FALSE(fs::exists(dir_ / "x" / "last"));
  EXPECT_FALSE(fs::exists(dir_ / "z" / "last"));
}

}  // namespace
}  // namespace skyear
