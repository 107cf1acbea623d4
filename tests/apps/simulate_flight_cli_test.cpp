// End-to-end test of `skyear simulate-flight` on the dev corpus (or the synthetic one where
// the dev recordings are absent, test::AnyCorpus): a 20 m route of three
// 1 s hovers, the one-line summary with its provenance, the files it writes, levels at
// mic 0, and a config error that names file and key with nothing written.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "audio/audio_file.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

class SimulateFlightCliTest : public ::testing::Test {
 protected:
  void SetUp() override { manifest_ = test::AnyCorpus().manifest; }
  std::string Command(const fs::path& flight, const fs::path& out, const std::string& extra = "") const {
    return test::SkyearBinary().string() + " --log-level warn simulate-flight --config " + flight.string() +
           " --manifest " + manifest_.string() + " --out " + out.string() + " " + extra;
  }
  fs::path WriteFlight(const std::string& name, const std::string& trajectory_extra = "") const {
    const fs::path p = dir_ / name;
    const fs::path configs = test::SourceDir() / "configs";
    WriteTextFileAtomic(p, "base_config: " + (configs / "default.yaml").string() + "\nscenario: " +
                               (configs / "scenarios" / "forest.yaml").string() + "\narray: " +
                               (configs / "arrays" / "circular7.yaml").string() +
                               "\ntrajectory:\n  waypoints_m: [[-10, 5, 15], [10, 5, 15]]\n  hover_seconds: 1\n" +
                               trajectory_extra);
    return p;
  }
  fs::path manifest_;
  test::TempDir dir_;
};

TEST_F(SimulateFlightCliTest, ShortForestRouteWithComponents) {
  const fs::path out = dir_ / "flight";
  const auto r = test::RunCommand(Command(WriteFlight("short.yaml"), out, "--seed 3 --write-components"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* part : {"simulate-flight: wrote 7 ch x 3.00 s at 48000 Hz", "3 hover points", "seed 3",
                           "scenario forest", "intensity law, waveform x d^-1.25 (intensity x d^-2.5)", "manifest.csv", "short.yaml"})
    EXPECT_TRUE(Contains(r.output, part)) << part << " not in: " << r.output;
  for (const char* f : {"array.wav", "victim.wav", "noise.wav", "poses.csv", "truth.json", "resolved_config.yaml"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const AudioInfo info = ProbeAudio(out / "array.wav");
  EXPECT_EQ(info.channels, 7);
  EXPECT_EQ(info.sample_rate, 48000);
  EXPECT_EQ(info.frames, 3 * 48000);
  const auto truth = nlohmann::json::parse(ReadTextFile(out / "truth.json"));
  EXPECT_EQ(truth["seed"], 3);
  EXPECT_EQ(truth["propagation"]["alpha"], 2.5);
  EXPECT_NEAR(truth["levels_db_spl"]["measured_mic0"]["uav_active"].get<double>(), 75.0, 1.0);
  EXPECT_NEAR(truth["levels_db_spl"]["measured_mic0"]["ambience_active"].get<double>(), 35.0, 1.0);
  EXPECT_EQ(truth["observations"].size(), 3u);
  EXPECT_GE(truth["victim"]["calls"].size(), 1u);
  EXPECT_TRUE(Contains(truth["corpus"]["manifest"].get<std::string>(), "manifest.csv"));
}

TEST_F(SimulateFlightCliTest, BadSpacingFailsNamingFileAndKeyWithNoOutput) {
  const fs::path out = dir_ / "never";
  const auto r = test::RunCommand(Command(WriteFlight("bad.yaml", "  spacing_m: 0\n"), out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(Contains(r.output, "bad.yaml: trajectory.spacing_m: expected a positive value")) << r.output;
  EXPECT_FALSE(fs::exists(out));
  const auto help = test::RunCommand(test::SkyearBinary().string() + " simulate-flight --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_TRUE(Contains(help.output, "--write-components")) << help.output;
}

}  // namespace
}  // namespace skyear
