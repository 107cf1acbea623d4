// Tests for evaluation/sweep_evaluation through `skyear sweep` on a 1 x 2 tiny grid of the
// synthetic corpus: one command trains, calibrates and evaluates (heights and SNRs) and writes
// the report; the report's table agrees with the evaluation folders it was made from; a second
// invocation does nothing again; a run whose calibration is replaced is evaluated again.
#include "evaluation/sweep_evaluation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/csv.h"
#include "core/error.h"
#include "core/files.h"
#include "evaluation/evaluator.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(SweepEvaluationTest, OneCommandTrainsCalibratesEvaluatesAndReportsAndResumes) {
  test::TempDir dir;
  auto r = test::RunCommand(test::SkyearBinary().string() + " --log-level warn synth-corpus --seconds 24 --out " +
                            (dir / "c").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  WriteTextFileAtomic(dir / "grid.yaml", "config: " + (test::SourceDir() / "configs" / "default.yaml").string() +
                                             "\nmodel_preset: tiny\nscenarios: [desert]\nmask_ratios: [0.25, 0.5]\n"
                                             "epochs: 2\nseed: 3\nout: " + (dir / "sweep").string() +
                                             "\nevaluate:\n  heights: [5, 10]\n  snr_db: [-5, 5]\n  count: 4\n"
                                             "  snr_count: 3\n  baselines: true\n");
  const std::string base =
      test::SkyearBinary().string() + " --threads 2 --log-level warn sweep --config " + (dir / "grid.yaml").string() +
      " --manifest " + (dir / "c" / "manifest.csv").string() +
      " --set train.samples_per_epoch=128 --set train.batch_size=32 --set train.validation_samples=32"
      " --set train.warmup_epochs=1 --set calibrate.victims_per_height=3 --set calibrate.victim_free=6"
      " --set calibrate.score_modes=[complementary] --set calibrate.score_norms=[raw,mel-mahalanobis]"
      " --set evaluate.dense_ae.training_mixes=32 --set evaluate.dense_ae.epochs=1";
  r = test::RunCommand(base + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 of 2 runs to calibrate, 2 at a time with 1 threads each"), std::string::npos) << r.output;
  const fs::path sweep = dir / "sweep", report = sweep / "report";
  for (const char* run : {"desert_rho0.250", "desert_rho0.500"}) EXPECT_TRUE(fs::exists(sweep / run / "calib.json")) << run;
  for (const char* f : {"report.md", "table.csv", "accuracy_vs_rho.png", "auc_vs_rho.png", "snr90_vs_rho.png",
                        "snr/detection_vs_snr.png"})
    EXPECT_TRUE(fs::exists(report / f)) << f << "\n" << r.output;

  // timing.json: every stage this invocation did, and their sum.
  const json timing = json::parse(ReadTextFile(sweep / "timing.json"));
  double sum = 0;
  for (const char* stage : {"train", "calibrate", "evaluate desert heights", "evaluate desert snr"}) {
    ASSERT_TRUE(timing["stages"].contains(stage)) << timing.dump();
    EXPECT_GT(timing["stages"][stage].get<double>(), 0) << stage;
    sum += timing["stages"][stage].get<double>();
  }
  EXPECT_NEAR(timing["total_seconds"].get<double>(), sum, 1e-6);

  // The table is the evaluation's: one row per detector and height, the same detection rates.
  const auto rows = ReadResultRows(sweep / "eval" / "desert_heights");
  const CsvTable table = ReadCsvFile(report / "table.csv");
  ASSERT_FALSE(table.records.empty());
  const auto& header = table.records.front().fields;
  auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return static_cast<size_t>(it - header.begin());
  };
  EXPECT_EQ(table.records.size(), 1 + 2u * (2 + 2)) << "a header, then 2 heights x (2 models + 2 baselines)";
  int matched = 0;
  for (size_t i = 1; i < table.records.size(); ++i) {
    const auto& row = table.records[i].fields;
    const std::string detector = row.at(column("detector"));
    const double height = std::stod(row.at(column("height_m")));
    const double detection = std::stod(row.at(column("detection_rate")));
    for (const auto& e : rows)
      if (e.detector == detector && e.height_m == height &&
          (detector != "mae" || std::abs(e.mask_ratio - std::stod(row.at(column("mask_ratio")))) < 1e-9)) {
        EXPECT_NEAR(e.detection_rate, detection, 1e-4) << detector << " at " << height << " m";
        ++matched;
      }
  }
  EXPECT_EQ(matched, 8);
  const std::string md = ReadTextFile(report / "report.md");
  EXPECT_NE(md.find("Best by balanced accuracy at D_th over the heights"), std::string::npos) << md;
  EXPECT_NE(md.find("4 victim audios per height"), std::string::npos) << md;
  EXPECT_EQ(Count(md, "| mae | 0."), 2u) << md;

  // Resumed: nothing left to do.
  r = test::RunCommand(base + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("0 of 2 runs to calibrate"), std::string::npos) << r.output;
  EXPECT_EQ(Count(r.output, "is current"), 2u) << r.output;

  // A run calibrated again makes its scenario's evaluations stale.
  fs::remove(sweep / "desert_rho0.500" / "calib.json");
  r = test::RunCommand(base + " --jobs 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 of 2 runs to calibrate"), std::string::npos) << r.output;
  EXPECT_EQ(Count(r.output, "is current"), 0u) << r.output;
  EXPECT_TRUE(fs::exists(sweep / "desert_rho0.500" / "calib.json"));

  // --report-only redraws from the folders alone; without them it names what is missing.
  r = test::RunCommand(base + " --report-only");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  fs::remove_all(sweep / "eval" / "desert_heights");
  r = test::RunCommand(base + " --report-only");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("desert_heights: no summary.json"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace skyear
