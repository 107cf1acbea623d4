// End-to-end tests of detection against SNR through the `skyear` program on a tiny desert
// model of the synthetic corpus: `skyear evaluate --snr-db` writes one row per detector and
// SNR (height empty), summary.json's snr50_db / snr90_db with their notes, auc_by_snr and
// false alarms per hour, detection_vs_snr.png, and says it used no propagation law; audio
// made at an SNR has that SNR measured from the WAVs `skyear mix --snr-db` writes; --snr-db
// with --heights is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "audio/audio_file.h"
#include "core/files.h"
#include "datasets/test_audio.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cols;
  std::string col;
  std::istringstream in(line);
  while (std::getline(in, col, ',')) cols.push_back(col);
  if (!line.empty() && line.back() == ',') cols.push_back("");
  return cols;
}

std::vector<std::vector<std::string>> ReadCsv(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(ReadTextFile(file));
  for (std::string line; std::getline(in, line);) rows.push_back(Split(line));
  return rows;
}

// Each test runs in a process of its own (ctest), so what a test needs is made on first use:
// the corpus always, the trained and calibrated model and its --snr-db evaluation only by the
// tests that read them.
class SnrEvaluationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const auto r = test::RunCommand(Skyear() + " synth-corpus --seconds 24 --out " + Corpus().parent_path().string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete eval_;
    eval_ = nullptr;
    delete dir_;
  }

  static std::string Skyear() { return test::SkyearBinary().string() + " --threads 1 --log-level warn"; }
  static std::string Config() { return (test::SourceDir() / "configs" / "default.yaml").string(); }
  static fs::path Corpus() { return dir_->path() / "corpus" / "manifest.csv"; }
  static fs::path Run() { return dir_->path() / "run_desert"; }
  static fs::path Eval() { return dir_->path() / "eval_snr"; }

  // A tiny desert model trained 1 epoch and calibrated on a small set, evaluated with
  // --snr-db 10 -20 0 (out of order on purpose) and both baselines.
  static const test::CommandResult& Evaluation() {
    if (eval_) return *eval_;
    auto r = test::RunCommand(Skyear() + " train --config " + Config() + " --manifest " + Corpus().string() +
                              " --scenario desert --model tiny --epochs 1 --set train.samples_per_epoch=128"
                              " --set train.batch_size=32 --set train.validation_samples=32 --set train.warmup_epochs=1"
                              " --seed 3 --out " + Run().string());
    if (r.exit_code == 0)
      r = test::RunCommand(Skyear() + " calibrate --checkpoint " + Run().string() + " --config " + Config() + " --manifest " +
                           Corpus().string() + " --set calibrate.victims_per_height=3 --set calibrate.victim_free=6");
    if (r.exit_code == 0)
      r = test::RunCommand(Skyear() + " evaluate --checkpoint " + Run().string() + " --config " + Config() + " --manifest " +
                           Corpus().string() + " --count 3 --snr-db 10 -20 0 --out " + Eval().string() +
                           " --set evaluate.dense_ae.training_mixes=32 --set evaluate.dense_ae.epochs=1");
    eval_ = new test::CommandResult(r);
    return *eval_;
  }

  static test::TempDir* dir_;
  static test::CommandResult* eval_;
};
test::TempDir* SnrEvaluationTest::dir_ = nullptr;
test::CommandResult* SnrEvaluationTest::eval_ = nullptr;

const std::set<std::string> kSnrs = {"-20", "0", "10"};

TEST_F(SnrEvaluationTest, ResultsHaveOneSnrRowPerDetectorAndSnr) {
  ASSERT_EQ(Evaluation().exit_code, 0) << Evaluation().output;
  const auto results = ReadCsv(Eval() / "results.csv");
  ASSERT_EQ(results.size(), 1u + 3);
  EXPECT_EQ(results[0], (std::vector<std::string>{"scenario", "mask_ratio", "height_m", "snr_db", "detection_rate",
                                                  "false_alarm_rate", "balanced_accuracy", "auc", "pauc"}));
  std::set<std::string> snrs;
  for (size_t i = 1; i < results.size(); ++i) {
    ASSERT_EQ(results[i].size(), 9u);
    EXPECT_EQ(results[i][2], "") << "height is empty on SNR rows";
    snrs.insert(results[i][3]);
  }
  EXPECT_EQ(snrs, kSnrs);
  // Rows in SNR order.
  EXPECT_EQ(results[1][3], "-20");
  EXPECT_EQ(results[3][3], "10");
  const auto baselines = ReadCsv(Eval() / "baselines.csv");
  ASSERT_EQ(baselines.size(), 1u + 2 * 3);
  EXPECT_EQ(baselines[0][0], "detector");
  EXPECT_EQ(baselines[0][3], "snr_db");
  std::map<std::string, std::set<std::string>> by_detector;
  for (size_t i = 1; i < baselines.size(); ++i) {
    EXPECT_EQ(baselines[i][2], "");
    by_detector[baselines[i][0]].insert(baselines[i][3]);
  }
  EXPECT_EQ(by_detector["band-energy"], kSnrs);
  EXPECT_EQ(by_detector["dense-ae"], kSnrs);

  // The test audio: victim rows have no height and the asked span SNR; 3 per SNR + 3 victim-free.
  const auto audio = ReadCsv(Eval() / "evaluation_audio.csv");
  ASSERT_EQ(audio.size(), 1u + 3 * 3 + 3);
  std::map<long, int> per_snr;
  for (size_t i = 1; i < audio.size(); ++i) {
    if (audio[i][3] != "1") continue;
    EXPECT_EQ(audio[i][2], "");
    const double snr = std::stod(audio[i][6]);
    const long target = std::lround(snr);
    EXPECT_NEAR(snr, target, 0.01);
    per_snr[target]++;
  }
  EXPECT_EQ(per_snr, (std::map<long, int>{{-20, 3}, {0, 3}, {10, 3}}));
}

TEST_F(SnrEvaluationTest, SummaryHasSnr50Snr90AucBySnrAndFalseAlarmsPerDetector) {
  ASSERT_EQ(Evaluation().exit_code, 0) << Evaluation().output;
  const json summary = json::parse(ReadTextFile(Eval() / "summary.json"));
  EXPECT_EQ(summary["mode"], "snr");
  EXPECT_EQ(summary["snr_db"], json({-20.0, 0.0, 10.0}));
  const json& sj = summary["scenarios"]["desert"];
  EXPECT_EQ(sj["mode"], "snr");
  EXPECT_EQ(sj["propagation"]["law"], "none");
  EXPECT_EQ(sj["propagation"]["note"], "victim scaled to span SNR; no propagation law");
  ASSERT_EQ(sj["models"].size(), 3u);  // the MAE and both baselines
  std::set<std::string> detectors;
  for (const json& mj : sj["models"]) {
    detectors.insert(mj["detector"].get<std::string>());
    EXPECT_TRUE(mj["false_alarms_per_hour"].is_number());
    EXPECT_TRUE(mj["threshold"].is_number());
    ASSERT_EQ(mj["auc_by_snr"].size(), 3u);
    ASSERT_EQ(mj["detection_by_snr"].size(), 3u);
    EXPECT_EQ(mj["auc_by_snr"][0]["snr_db"], -20.0);
    std::vector<std::pair<double, double>> curve;
    for (const json& p : mj["detection_by_snr"]) {
      EXPECT_EQ(p["victim_audios"], 3);
      EXPECT_NEAR(p["mean_measured_snr_db"].get<double>(), p["snr_db"].get<double>(), 0.01);
      curve.emplace_back(p["snr_db"].get<double>(), p["detection_rate"].get<double>());
    }
    for (const auto& [key, level] : {std::make_pair("snr50", 0.5), std::make_pair("snr90", 0.9)}) {
      const std::string k(key);
      ASSERT_TRUE(mj.contains(k + "_db")) << mj.dump();
      const json& v = mj[k + "_db"];
      if (v.is_null()) {
        // null: reached at the lowest SNR already, or never.
        const std::string note = mj.at(k + "_note").get<std::string>();
        if (curve.front().second >= level) {
          EXPECT_EQ(note, "at or below -20 dB");
        } else {
          EXPECT_EQ(note.rfind("not reached", 0), 0u) << note;
          for (const auto& [snr, rate] : curve) EXPECT_LT(rate, level);
        }
      } else {
        // A crossing lies between two measured SNRs, above a point below the level.
        EXPECT_FALSE(mj.contains(k + "_note"));
        EXPECT_GT(v.get<double>(), -20.0);
        EXPECT_LE(v.get<double>(), 10.0);
        EXPECT_LT(curve.front().second, level);
      }
    }
  }
  EXPECT_EQ(detectors, (std::set<std::string>{"mae", "band-energy", "dense-ae"}));
}

TEST_F(SnrEvaluationTest, WritesTheSnrFigureAndSaysTheMode) {
  ASSERT_EQ(Evaluation().exit_code, 0) << Evaluation().output;
  const std::string& out = Evaluation().output;
  EXPECT_NE(out.find("mode: victim-span SNR -20 0 10 dB (victim scaled to span SNR; no propagation law)"), std::string::npos)
      << out;
  EXPECT_NE(out.find("seed 0"), std::string::npos) << out;
  EXPECT_NE(out.find("config " + Config()), std::string::npos) << out;
  EXPECT_NE(out.find("evaluation corpus " + Corpus().string()), std::string::npos) << out;
  EXPECT_NE(out.find("snr_dB"), std::string::npos) << out;
  EXPECT_NE(out.find("SNR50"), std::string::npos) << out;
  EXPECT_NE(out.find("SNR90"), std::string::npos) << out;
  EXPECT_EQ(out.find("propagation law per scenario"), std::string::npos) << out;
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) GTEST_SKIP() << "gnuplot is not installed";
  for (const char* png : {"detection_vs_snr.png", "auc_vs_snr.png", "accuracy_vs_rho.png"}) {
    ASSERT_TRUE(fs::is_regular_file(Eval() / png)) << png;
    EXPECT_EQ(ReadTextFile(Eval() / png).substr(1, 3), "PNG") << png;
  }
  EXPECT_NE(out.find("detection_vs_snr.png"), std::string::npos) << out;
  // plot-results redraws the SNR figures from the CSVs.
  const fs::path replot = dir_->path() / "replot";
  const auto r = test::RunCommand(Skyear() + " plot-results --in " + Eval().string() + " --out " + replot.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::is_regular_file(replot / "detection_vs_snr.png")) << r.output;
}

TEST_F(SnrEvaluationTest, SnrWithHeightsIsRefused) {
  // Refused before any model is read, so no model is trained for this test.
  const fs::path out = dir_->path() / "both";
  const auto r = test::RunCommand(Skyear() + " evaluate --checkpoint " + Run().string() + " --config " + Config() +
                                  " --manifest " + Corpus().string() + " --count 2 --no-baselines --heights 5 10 --snr-db 0 5"
                                  " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--snr-db"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mutually exclusive with --heights"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "results.csv"));
  // A repeated SNR is refused too.
  const auto d = test::RunCommand(Skyear() + " evaluate --checkpoint " + Run().string() + " --config " + Config() +
                                  " --manifest " + Corpus().string() + " --count 2 --no-baselines --snr-db 0 0"
                                  " --out " + out.string());
  EXPECT_EQ(d.exit_code, 1) << d.output;
  EXPECT_NE(d.output.find("--snr-db: 0 dB given twice"), std::string::npos) << d.output;
}

TEST_F(SnrEvaluationTest, MixAtSnrHasThatSnrInTheWrittenComponents) {
  const fs::path out = dir_->path() / "mix_snr";
  const auto r = test::RunCommand(Skyear() + " mix --config " + Config() + " --manifest " + Corpus().string() +
                                  " --scenario desert --snr-db -12.5 --count 4 --seed 2 --write-components --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("victim scaled to span SNR; no propagation law"), std::string::npos) << r.output;
  const auto labels = ReadCsv(out / "labels.csv");
  ASSERT_EQ(labels.size(), 1u + 4);
  for (size_t i = 1; i < labels.size(); ++i) {
    const auto& row = labels[i];
    ASSERT_EQ(row.size(), 6u);
    EXPECT_EQ(row[4], "") << "no distance in SNR mode";
    const std::string stem = fs::path(row[0]).stem().string();
    const AudioBuffer bg = ReadAudio(out / (stem + ".background.wav"));
    const AudioBuffer victim = ReadAudio(out / (stem + ".victim.wav"));
    const int64_t b = std::llround(std::stod(row[2]) * bg.sample_rate), e = std::llround(std::stod(row[3]) * bg.sample_rate);
    EXPECT_NEAR(SpanSnrDb(victim.samples, bg.samples, b, e), -12.5, 0.5) << row[0];
    EXPECT_NEAR(std::stod(row[5]), -12.5, 0.5) << row[0];
  }
  const json mix = json::parse(ReadTextFile(out / "mix.json"));
  EXPECT_EQ(mix["mode"], "snr");
  EXPECT_EQ(mix["snr_db_target"], -12.5);
  EXPECT_FALSE(mix.contains("height_m"));
  // --height and --snr-db together, or neither, is a usage error.
  const auto both = test::RunCommand(Skyear() + " mix --config " + Config() + " --manifest " + Corpus().string() +
                                     " --scenario desert --height 5 --snr-db 0 --count 1 --out " + (out / "x").string());
  EXPECT_EQ(both.exit_code, 2) << both.output;
  const auto neither = test::RunCommand(Skyear() + " mix --config " + Config() + " --manifest " + Corpus().string() +
                                        " --scenario desert --count 1 --out " + (out / "y").string());
  EXPECT_EQ(neither.exit_code, 2) << neither.output;
  EXPECT_NE(neither.output.find("--height or --snr-db"), std::string::npos) << neither.output;
}

}  // namespace
}  // namespace skyear
