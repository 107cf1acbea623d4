// End-to-end tests for calibrate/calibrator and evaluation/evaluator through the `skyear`
// program on a tiny model of the synthetic corpus: calibration and evaluation share no
// seed, no victim and no background recording; calib.json and results.csv carry what they promise,
// with window AUCs well above chance (calibration; MAE and band-energy at 5 m); bad
// input (a checkpoint of another scenario, an empty victim set, a count of 0, a
// calibration of another model) fails with a clear error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

class EvaluatorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    auto r = test::RunCommand(Skyear() + " synth-corpus --seconds 24 --out " + Corpus().parent_path().string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    for (const std::string scenario : {"desert", "forest"}) {
      r = test::RunCommand(Skyear() + " train --config " + Config() + " --manifest " + Corpus().string() + " --scenario " +
                           scenario + " --model tiny --epochs 2 --set train.samples_per_epoch=128 --set train.batch_size=32"
                           " --set train.validation_samples=32 --set train.warmup_epochs=1 --seed 3 --out " + Run(scenario).string());
      ASSERT_EQ(r.exit_code, 0) << r.output;
    }
    r = test::RunCommand(Skyear() + " calibrate --checkpoint " + Run("desert").string() + " --config " + Config() +
                         " --manifest " + Corpus().string() + kSmall);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }

  static std::string Skyear() { return test::SkyearBinary().string() + " --threads 1 --log-level warn"; }
  static std::string Config() { return (test::SourceDir() / "configs" / "default.yaml").string(); }
  static fs::path Corpus() { return dir_->path() / "corpus" / "manifest.csv"; }
  static fs::path Run(const std::string& scenario) { return dir_->path() / ("run_" + scenario); }
  // Height mode (the bounds below were measured at the scenario heights).
  // Every adaptive candidate (the defaults are none and 1/1 only).
  static constexpr const char* kSmall =
      " --set calibrate.victims_per_height=3 --set calibrate.victim_free=6 --set calibrate.snr_db=[]"
      " --set calibrate.adaptive_modes=[none,median,cfar] --set calibrate.confirm=[1/1,2/3]";
  static constexpr const char* kFastBaselines = " --set evaluate.dense_ae.training_mixes=32 --set evaluate.dense_ae.epochs=1";

  static test::TempDir* dir_;
};
test::TempDir* EvaluatorTest::dir_ = nullptr;

// The `column` of the row of a results.csv or baselines.csv whose `key_column` is `key` and
// whose height_m is `height`, by header name.
double CsvValue(const std::string& csv, const std::string& key_column, const std::string& key, const std::string& height,
                const std::string& column) {
  auto split = [](const std::string& line) {
    std::vector<std::string> cols;
    std::string col;
    std::istringstream ls(line);
    while (std::getline(ls, col, ',')) cols.push_back(col);
    return cols;
  };
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  const auto header = split(line);
  auto index = [&](const std::string& name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t k = index(key_column), h = index("height_m"), c = index(column);
  while (std::getline(in, line)) {
    const auto cols = split(line);
    if (std::max({k, h, c}) < cols.size() && cols[k] == key && cols[h] == height) return std::stod(cols[c]);
  }
  ADD_FAILURE() << "no " << column << " where " << key_column << " is " << key << " at " << height << " m in:\n" << csv;
  return std::nan("");
}

TEST_F(EvaluatorTest, CalibrationFileHasThresholdMetricsAndProvenance) {
  const json j = json::parse(ReadTextFile(Run("desert") / "calib.json"));
  for (const char* key : {"threshold", "policy", "auc", "pauc", "tpr", "fpr", "false_alarms_per_hour",
                          "detection_rate_by_height", "counts", "seeds", "corpus", "propagation", "score_mode", "config_hash"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["policy"], "target-far");
  EXPECT_EQ(j["propagation"]["law"], "intensity");
  EXPECT_EQ(j["detection_rate_by_height"].size(), 4u);  // desert: 5, 10, 15, 20 m
  EXPECT_EQ(j["seeds"].size(), 4u * 3 + 6);
  EXPECT_EQ(j["counts"]["victim_free_audios"], 6);
  // The calibration set's window AUC and pAUC: a pipeline that misplaces the victim span,
  // inverts the score or scores noise gives ~0.5 or less. Measured on 16 runs of this setup
  // (synth-corpus seeds 0-3 x train seeds 3 and 7, amplitude and intensity law): AUC 0.931
  // to 1.000, pAUC(0.1) 0.920 to 1.000.
  EXPECT_GE(j["auc"].get<double>(), 0.8);
  EXPECT_GE(j["pauc"].get<double>(), 0.75);
  // No victim-free window fires at the threshold: 1 false alarm per hour allows none in 72 s.
  EXPECT_EQ(j["counts"]["false_alarm_events"], 0);
  EXPECT_TRUE(fs::is_regular_file(Run("desert") / "calib_scores.h5"));
  // The candidates kSmall asks for: every scoring as is, minus the running median and as a
  // CFAR score, each on its own and 2 of 3; every audio after a lead-in of the longest warm-up
  // (16 history + 2 guard windows, and 2 more for 2 of 3).
  ASSERT_EQ(j["adaptive_candidates"].size(), 6u) << j["adaptive_candidates"].dump();
  EXPECT_EQ(j["set"]["lead_in_windows"], 20);
  auto ending = [&](const std::string& suffix) {
    size_t with = 0;
    for (auto it = j["scoring_auc"].begin(); it != j["scoring_auc"].end(); ++it) {
      const std::string key = it.key();
      if (key.size() > suffix.size() && key.substr(key.size() - suffix.size()) == suffix) {
        ++with;
        EXPECT_TRUE(j["scoring_auc"].contains(key.substr(0, key.size() - suffix.size()))) << key;
      }
    }
    return with;
  };
  EXPECT_EQ(6 * ending("+median"), j["scoring_auc"].size()) << j["scoring_auc"].dump();
  EXPECT_EQ(6 * ending("+cfar"), j["scoring_auc"].size());
  EXPECT_EQ(2 * ending("+2of3"), j["scoring_auc"].size());
  const std::string chosen = j["adaptive"]["mode"];
  EXPECT_TRUE(chosen == "none" || chosen == "median" || chosen == "cfar") << chosen;
  EXPECT_EQ(j["adaptive"]["cfar"]["history_windows"], 16);
}

// The default calibration scales its victims to span SNRs and reports each; candidate score
// mask shapes and ratios and the band norms are scored and named, the one with the best
// balanced accuracy at its own threshold is kept, and evaluation scores with its ratio and
// shape.
TEST_F(EvaluatorTest, CalibrationAtSnrsChoosesAmongScoreMaskRatiosAndReportsEachSnr) {
  const fs::path out = dir_->path() / "snr_calib" / "calib.json";
  const auto r = test::RunCommand(
      Skyear() + " calibrate --checkpoint " + Run("desert").string() + " --config " + Config() + " --manifest " +
      Corpus().string() + " --out " + out.string() +
      " --set calibrate.victims_per_height=3 --set calibrate.victim_free=6 --set calibrate.score_modes=[complementary]"
      " --set calibrate.score_mask_ratios=[0.1,0.5] --set calibrate.score_norms=[raw,zscore,band-zscore,mel-mahalanobis]"
      " --set calibrate.score_mask_shapes=[random,time] --set calibrate.adaptive_modes=[none] --set calibrate.confirm=[1/1]");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("victims scaled to span SNRs"), std::string::npos) << r.output;
  const json j = json::parse(ReadTextFile(out));
  EXPECT_EQ(j["set"]["snr_db"], json({-10, -5, 0, 5}));
  EXPECT_TRUE(j["set"]["heights_m"].empty());
  EXPECT_EQ(j["detection_rate_by_snr_db"].size(), 4u);
  EXPECT_EQ(j["window_auc_by_snr_db"].size(), 4u);
  EXPECT_FALSE(j.contains("detection_rate_by_height"));
  EXPECT_EQ(j["seeds"].size(), 4u * 3 + 6);
  // 2 shapes x 2 ratios x 1 mode x 2 spaces x 4 norms, each named with its shape and ratio
  EXPECT_EQ(j["scoring_auc"].size(), 32u);
  EXPECT_EQ(j["scoring_operating_point"].size(), 32u);
  EXPECT_EQ(j["set"]["lead_in_windows"], 0);  // no adaptive candidate, no lead-in
  for (const char* key : {"random/rho0.10/complementary/input/band-zscore", "time/rho0.50/complementary/normalized/zscore",
                          "time/rho0.10/complementary/input/mel-mahalanobis"})
    EXPECT_TRUE(j["scoring_auc"].contains(key)) << key << " in " << j["scoring_auc"].dump();
  const double chosen = j["score_mask_ratio"].get<double>();
  EXPECT_TRUE(chosen == 0.1 || chosen == 0.5) << chosen;
  const std::string shape = j["score_mask_shape"].get<std::string>();
  EXPECT_TRUE(shape == "random" || shape == "time") << shape;
  // The default criterion: no candidate reaches a higher balanced accuracy at its own D_th
  // than the chosen one, whose threshold is calib.json's.
  EXPECT_EQ(j["choose_by"], "operating-point");
  const std::string chosen_name = shape + "/rho" + (chosen == 0.1 ? "0.10" : "0.50") + "/complementary/" +
                                  j["score_space"].get<std::string>() + "/" + j["score_norm"].get<std::string>();
  ASSERT_TRUE(j["scoring_operating_point"].contains(chosen_name)) << chosen_name;
  const json& best = j["scoring_operating_point"][chosen_name];
  EXPECT_DOUBLE_EQ(best["threshold"].get<double>(), j["threshold"].get<double>());
  for (auto it = j["scoring_operating_point"].begin(); it != j["scoring_operating_point"].end(); ++it)
    EXPECT_LE(it.value()["balanced_accuracy"].get<double>(), best["balanced_accuracy"].get<double>() + 1e-12) << it.key();
  // Seeds of SNR-mode victims are no height's: none equals a height-mode calibration seed.
  const json heights = json::parse(ReadTextFile(Run("desert") / "calib.json"));
  std::set<uint64_t> height_victim_seeds;
  for (size_t i = 0; i < 4u * 3; ++i) height_victim_seeds.insert(heights["seeds"][i].get<uint64_t>());
  for (size_t i = 0; i < 4u * 3; ++i) EXPECT_EQ(height_victim_seeds.count(j["seeds"][i].get<uint64_t>()), 0u);

  const fs::path eval = dir_->path() / "snr_calib_eval";
  const auto e = test::RunCommand(Skyear() + " evaluate --checkpoint " + Run("desert").string() + " --calibration " +
                                  out.string() + " --config " + Config() + " --manifest " + Corpus().string() +
                                  " --count 2 --no-baselines --snr-db 0 --out " + eval.string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const json summary = json::parse(ReadTextFile(eval / "summary.json"));
  EXPECT_EQ(summary["scenarios"]["desert"]["models"][0]["score_mask_ratio"].get<double>(), chosen);
  EXPECT_EQ(summary["scenarios"]["desert"]["models"][0]["score_mask_shape"].get<std::string>(), shape);
}

// A fine-tuned model has heard its parent's training recordings too: calibration keeps them
// out, and refuses when the parent run is gone (nothing then proves the audio held out).
TEST_F(EvaluatorTest, CalibrationOfAFineTunedModelExcludesItsParentsTrainingFiles) {
  // The child trains on the corpus less two UAV recordings: 3 of its 4 UAV groups train (the
  // split holds out 30%), against 4 of the parent's 6.
  std::istringstream in(ReadTextFile(Corpus()));
  std::string line, kept;
  int uav = 0;
  while (std::getline(in, line))
    if (line.find(",uav,") == std::string::npos || ++uav > 2) kept += line + "\n";
  const fs::path manifest = Corpus().parent_path() / "fewer_uav.csv";
  WriteTextFileAtomic(manifest, kept);
  const fs::path parent = dir_->path() / "parent_copy", child = dir_->path() / "child";
  fs::copy(Run("desert"), parent, fs::copy_options::recursive);
  auto r = test::RunCommand(Skyear() + " train --config " + Config() + " --manifest " + manifest.string() +
                            " --scenario desert --model tiny --epochs 1 --set train.samples_per_epoch=32 --set "
                            "train.batch_size=32 --set train.validation_samples=32 --set train.warmup_epochs=1 --seed 4"
                            " --init-from " + parent.string() + " --out " + child.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunCommand(Skyear() + " calibrate --checkpoint " + child.string() + " --config " + Config() + " --manifest " +
                       Corpus().string() + kSmall);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json parent_calib = json::parse(ReadTextFile(Run("desert") / "calib.json"));
  const json child_calib = json::parse(ReadTextFile(child / "calib.json"));
  EXPECT_GE(child_calib["corpus"]["training_files_excluded"].get<int>(),
            parent_calib["corpus"]["training_files_excluded"].get<int>());

  fs::remove_all(parent);
  r = test::RunCommand(Skyear() + " calibrate --checkpoint " + child.string() + " --config " + Config() + " --manifest " +
                       Corpus().string() + " --out " + (dir_->path() / "orphan.json").string() + kSmall);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("parent run"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not found"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_->path() / "orphan.json"));
}

TEST_F(EvaluatorTest, CalibrationAndEvaluationShareNoSeedAndNoRecording) {
  const fs::path out = dir_->path() / "eval";
  const auto r = test::RunCommand(Skyear() + " evaluate --checkpoint " + Run("desert").string() + " --config " + Config() +
                                  " --manifest " + Corpus().string() + " --count 4 --out " + out.string() + kFastBaselines);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json calib = json::parse(ReadTextFile(Run("desert") / "calib.json"));
  std::set<uint64_t> calib_seeds;
  for (const auto& s : calib["seeds"]) calib_seeds.insert(s.get<uint64_t>());
  std::set<std::string> calib_victims;
  for (const auto& f : calib["calibration_victim_files"]) calib_victims.insert(f.get<std::string>());
  ASSERT_GE(calib_victims.size(), 2u);

  std::istringstream csv(ReadTextFile(out / "evaluation_audio.csv"));
  std::string line;
  std::getline(csv, line);
  ASSERT_EQ(line, "scenario,seed,height_m,has_victim,victim_start_s,victim_end_s,snr_db,victim_files");
  int audios = 0, victim_clips = 0;
  while (std::getline(csv, line)) {
    ++audios;
    std::vector<std::string> cols;
    std::string col;
    std::istringstream ls(line);
    while (std::getline(ls, col, ',')) cols.push_back(col);
    ASSERT_EQ(cols.size(), 8u) << line;
    EXPECT_EQ(calib_seeds.count(std::stoull(cols[1])), 0u) << "seed shared with calibration: " << line;
    std::string files = cols[7].substr(1, cols[7].size() - 2);
    std::istringstream fs_(files);
    std::string f;
    while (std::getline(fs_, f, ';')) {
      ++victim_clips;
      EXPECT_EQ(calib_victims.count(f), 0u) << "victim recording used by calibration: " << f;
    }
  }
  EXPECT_EQ(audios, 4 * 4 + 4);
  EXPECT_EQ(victim_clips, 4 * 4 * 2);  // two clips per victim audio

  // The held-out background is split too: evaluation's UAV and ambience recordings are not
  // calibration's, and neither is empty.
  std::set<std::string> calib_background;
  for (const auto& f : calib["calibration_background_files"]) calib_background.insert(f.get<std::string>());
  const json summary = json::parse(ReadTextFile(out / "summary.json"));
  const json& eval_background = summary["scenarios"]["desert"]["background_files"];
  ASSERT_GE(calib_background.size(), 2u);
  ASSERT_GE(eval_background.size(), 2u);
  for (const auto& f : eval_background)
    EXPECT_EQ(calib_background.count(f.get<std::string>()), 0u) << "background recording used by calibration: " << f;

  // Every audio follows the calibration's lead-in, and the baselines chose among the same
  // adaptive candidates as the MAE.
  EXPECT_EQ(summary["scenarios"]["desert"]["lead_in_windows"], 20);
  for (const auto& m : summary["scenarios"]["desert"]["models"]) {
    // Every detector's window scores are kept as an HDF5 file (its 8-byte signature).
    const std::string scores = ReadTextFile(out / m["scores_file"].get<std::string>());
    EXPECT_EQ(scores.substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8)) << m["scores_file"];
    EXPECT_EQ(m["scores_file"].get<std::string>().rfind("scores/desert_", 0), 0u) << m["scores_file"];
    EXPECT_EQ(m["adaptive"]["cfar"]["guard_windows"], 2) << m.dump();
    if (m["detector"] == "mae") {
      EXPECT_EQ(m["adaptive"], calib["adaptive"]);
      continue;
    }
    EXPECT_EQ(m["scoring"]["adaptive"], m["adaptive"]) << m.dump();
    for (const char* suffix : {"+median", "+cfar", "+2of3", "+cfar+2of3"})
      EXPECT_TRUE(m["scoring"]["scoring_auc"].contains(m["detector"].get<std::string>() + suffix)) << m.dump();
  }

  const std::string results = ReadTextFile(out / "results.csv");
  EXPECT_EQ(results.substr(0, results.find('\n')),
            "scenario,mask_ratio,height_m,snr_db,detection_rate,false_alarm_rate,balanced_accuracy,auc,pauc");
  EXPECT_EQ(std::count(results.begin(), results.end(), '\n'), 1 + 4);
  const std::string baselines = ReadTextFile(out / "baselines.csv");
  EXPECT_NE(baselines.find("band-energy,desert,5,"), std::string::npos);
  EXPECT_NE(baselines.find("dense-ae,desert,20,"), std::string::npos);
  // At the nearest height the victim is loud on the synthetic corpus, and both the MAE and
  // the band-energy baseline separate its windows well: measured on the 16 runs above,
  // window AUC at 5 m 0.942 to 1.000 (MAE) and 0.940 to 1.000 (band-energy).
  EXPECT_GE(CsvValue(results, "mask_ratio", "0.100", "5", "auc"), 0.8);
  EXPECT_GE(CsvValue(baselines, "detector", "band-energy", "5", "auc"), 0.8);
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}

TEST_F(EvaluatorTest, CheckpointOfAnotherScenarioIsRefused) {
  const auto r = test::RunCommand(Skyear() + " calibrate --checkpoint " + Run("desert").string() + " --scenario forest --config " +
                                  Config() + " --manifest " + Corpus().string() + " --out " + (dir_->path() / "x.json").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("is a model of scenario desert"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_->path() / "x.json"));
  // A desert calibration given to the forest model.
  const auto e = test::RunCommand(Skyear() + " evaluate --checkpoint " + Run("forest").string() + " --calibration " +
                                  (Run("desert") / "calib.json").string() + " --config " + Config() + " --manifest " +
                                  Corpus().string() + " --count 2 --no-baselines --out " + (dir_->path() / "e2").string());
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.output.find("calibration of scenario desert"), std::string::npos) << e.output;
}

TEST_F(EvaluatorTest, EmptyVictimSetIsRefused) {
  // The same corpus without its victim rows.
  std::istringstream in(ReadTextFile(Corpus()));
  std::string line, kept;
  while (std::getline(in, line))
    if (line.find(",victim,") == std::string::npos) kept += line + "\n";
  const fs::path manifest = Corpus().parent_path() / "no_victims.csv";
  WriteTextFileAtomic(manifest, kept);
  const auto r = test::RunCommand(Skyear() + " calibrate --checkpoint " + Run("desert").string() + " --config " + Config() +
                                  " --manifest " + manifest.string() + " --out " + (dir_->path() / "y.json").string() + kSmall);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("victim recordings"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_->path() / "y.json"));
  const auto e = test::RunCommand(Skyear() + " evaluate --checkpoint " + Run("desert").string() + " --config " + Config() +
                                  " --manifest " + manifest.string() + " --count 2 --no-baselines --out " +
                                  (dir_->path() / "e3").string());
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.output.find("victim recordings are left"), std::string::npos) << e.output;
}

TEST_F(EvaluatorTest, CountOfZeroIsRefused) {
  const auto r = test::RunCommand(Skyear() + " evaluate --checkpoint " + Run("desert").string() + " --config " + Config() +
                                  " --manifest " + Corpus().string() + " --count 0 --out " + (dir_->path() / "e4").string());
  EXPECT_EQ(r.exit_code, 2) << "a usage error, refused by the command line";
  EXPECT_NE(r.output.find("--count: expected a number in (0, 1000000], got 0"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_->path() / "e4" / "results.csv"));
}

}  // namespace
}  // namespace skyear
