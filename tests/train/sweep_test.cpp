// Tests for train/sweep through `skyear sweep`: the paper's 34-run grid, --index and --jobs
// on a 2 x 2 tiny grid, skipping completed runs (only when trained with the same configuration), the summary.
#include "train/sweep.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

TEST(SweepTest, ShippedGridIsThePapers34Runs) {
  const LoadedSweep s = LoadSweep(test::SourceDir() / "configs" / "sweep.yaml");
  ASSERT_EQ(s.runs.size(), 34u);
  EXPECT_EQ(s.runs[0].scenario, "desert");
  EXPECT_DOUBLE_EQ(s.runs[0].mask_ratio, 0.0);
  EXPECT_DOUBLE_EQ(s.runs[16].mask_ratio, 0.9);
  EXPECT_EQ(s.runs[17].scenario, "forest");
  const auto r = test::RunCommand(test::SkyearBinary().string() + " sweep --list --config " +
                                  (test::SourceDir() / "configs" / "sweep.yaml").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 35) << r.output;
  EXPECT_NE(r.output.find(" 33 forest   0.900"), std::string::npos) << r.output;
}

// A corrupt state.json was read as "0 epochs done" and the run silently retrained over itself.
TEST(SweepTest, ACorruptCheckpointStateIsAnErrorNamingTheRun) {
  test::TempDir dir;
  const SweepRun run{3, "forest", 0.5, dir / "forest_rho0.500"};
  EXPECT_EQ(CompletedEpochs(run), 0) << "no folder yet: nothing done";
  fs::create_directories(run.out / "last");
  EXPECT_EQ(CompletedEpochs(run), 0) << "an empty last/: nothing done";
  WriteTextFileAtomic(run.out / "last" / "state.json", "{\"epoch\": 4, \"hist");
  test::ExpectThrowNaming<InputError>([&] { CompletedEpochs(run); }, {"sweep run 3", "forest", "forest_rho0.500", "cannot be read"});
}

TEST(SweepTest, IndexAndJobsOnATinyGrid) {
  test::TempDir dir;
  auto r = test::RunCommand(test::SkyearBinary().string() + " --log-level warn synth-corpus --seconds 16 --out " +
                            (dir / "c").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  WriteTextFileAtomic(dir / "grid.yaml", "config: " + (test::SourceDir() / "configs" / "default.yaml").string() +
                                             "\nmodel_preset: tiny\nscenarios: [desert, forest]\nmask_ratios: [0.0, 0.5]\n"
                                             "epochs: 1\nseed: 3\nout: " + (dir / "sweep").string() + "\n");
  const std::string base = test::SkyearBinary().string() + " --threads 2 --log-level warn sweep --config " +
                           (dir / "grid.yaml").string() + " --manifest " + (dir / "c" / "manifest.csv").string() +
                           " --set train.samples_per_epoch=64 --set train.batch_size=32 --set train.validation_samples=32"
                           " --set train.workers=0 --set train.norm_samples=32";
  r = test::RunCommand(base + " --index 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("run 3 (forest, rho 0.500)"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "sweep" / "forest_rho0.500" / "last" / "model.pt"));
  EXPECT_FALSE(fs::exists(dir / "sweep" / "desert_rho0.000"));
  r = test::RunCommand(base + " --jobs 2 --train-only");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("3 of 4 runs to do, 2 at a time with 1 threads each"), std::string::npos) << r.output;
  for (const char* run : {"desert_rho0.000", "desert_rho0.500", "forest_rho0.000", "forest_rho0.500"})
    EXPECT_TRUE(fs::exists(dir / "sweep" / run / "last" / "state.json")) << run;
  std::ifstream csv(dir / "sweep" / "summary.csv");
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header, "scenario,mask_ratio,epochs,best_epoch,best_val_loss,final_val_loss,out");
  int rows = 0;
  while (std::getline(csv, row)) {
    ++rows;
    EXPECT_NE(row.find(",1,1,"), std::string::npos) << row;
  }
  EXPECT_EQ(rows, 4);
  r = test::RunCommand(base + " --index 3");
  EXPECT_NE(r.output.find("complete (1 epochs), skipped"), std::string::npos) << r.output;
  // A changed default (here a --set) must not reuse the complete runs as if they were its own.
  for (const char* how : {" --index 3", " --jobs 2 --train-only"}) {
    r = test::RunCommand(base + " --set train.foreground.probability=0.5" + how);
    EXPECT_NE(r.exit_code, 0) << how << r.output;
    EXPECT_NE(r.output.find("trained with another configuration"), std::string::npos) << how << r.output;
    EXPECT_NE(r.output.find(std::string(how) == " --index 3" ? "forest_rho0.500" : "desert_rho0.000"), std::string::npos)
        << how << r.output;
    EXPECT_NE(r.output.find("train_resolved.foreground.probability differs"), std::string::npos) << how << r.output;
    EXPECT_EQ(r.output.find("skipped"), std::string::npos) << how << r.output;
  }
  // A later stage's option does not make a trained model another run.
  r = test::RunCommand(base + " --set calibrate.tail=empirical --index 3");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("complete (1 epochs), skipped"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace skyear
