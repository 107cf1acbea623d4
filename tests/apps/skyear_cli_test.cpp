// End-to-end tests of the `skyear` program: exit codes, messages naming the culprit, and
// no partial output after a failure.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

std::string Skyear() { return test::SkyearBinary().string(); }
std::string SkyearData() { return SKYEAR_DATA_BINARY; }
std::string Config() { return (test::SourceDir() / "configs" / "default.yaml").string(); }

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(SkyearCliTest, HelpVersionAndUsageErrors) {
  auto r = test::RunCommand(Skyear() + " --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* cmd : {"synth-corpus", "corpus", "features", "mix"}) EXPECT_TRUE(Contains(r.output, cmd)) << cmd;
  r = test::RunCommand(Skyear() + " --version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(Contains(r.output, "skyear 0."));
  r = test::RunCommand(Skyear() + " mix --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(Contains(r.output, "--victim-free"));
  r = test::RunCommand(Skyear() + " synth-corpus --out " + (fs::temp_directory_path() / "skyear-never").string() + " --frobnicate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(Contains(r.output, "frobnicate")) << r.output;
  EXPECT_FALSE(fs::exists(fs::temp_directory_path() / "skyear-never")) << "a usage error runs nothing";
  r = test::RunCommand(Skyear() + " synth-corpus");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(Contains(r.output, "--out is required")) << r.output;
  r = test::RunCommand(Skyear() + " --log-level loud synth-corpus --out /tmp/x");
  EXPECT_NE(r.exit_code, 0);
}

// Global options after the subcommand, as people type them; range errors in words.
TEST(SkyearCliTest, GlobalOptionsAfterTheSubcommandAndReadableRangeErrors) {
  test::TempDir dir;
  auto r = test::RunCommand(Skyear() + " synth-corpus --threads 1 --log-level warn --seconds 1 --out " + (dir / "c").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "c" / "manifest.csv"));
  r = test::RunCommand(Skyear() + " synth-corpus --seconds 0 --out " + (dir / "d").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(Contains(r.output, "expected a number in (0, 3600] s, got 0")) << r.output;
  EXPECT_FALSE(Contains(r.output, "1797693134862315")) << r.output;
  r = test::RunCommand(Skyear() + " synth-corpus --seconds abc --out " + (dir / "d").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(Contains(r.output, "got 'abc'")) << r.output;
  r = test::RunCommand(Skyear() + " mix --config x --manifest y --scenario desert --height abc --count 1 --out z");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(Contains(r.output, "1797693134862315")) << r.output;
  // 100000 threads made every command hang starting them: capped, with a warning.
  r = test::RunCommand(Skyear() + " --threads 100000 synth-corpus --seconds 1 --out " + (dir / "e").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Contains(r.output, "--threads 100000: more than 4x this machine's")) << r.output;
}

class CliDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto r = test::RunCommand(Skyear() + " --log-level warn synth-corpus --seconds 8 --out " + (dir_ / "corpus").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    manifest_ = (dir_ / "corpus" / "manifest.csv").string();
  }
  test::TempDir dir_;
  std::string manifest_;
};

TEST_F(CliDataTest, UnknownConfigKeyFailsWithNoOutput) {
  WriteTextFileAtomic(dir_ / "bad.yaml", "frontend:\n  mel:\n    n_mel: 64\n");
  const auto out = dir_ / "f.h5";
  const auto r = test::RunCommand(Skyear() + " features --config " + (dir_ / "bad.yaml").string() + " --manifest " +
                                  manifest_ + " --scenario desert --output " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(Contains(r.output, "bad.yaml: unknown key frontend.mel.n_mel (line 3)")) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliDataTest, PatchNotDividingFFails) {
  const auto out = dir_ / "f.h5";
  const auto r = test::RunCommand(Skyear() + " features --config " + Config() + " --set patch.size=10 --manifest " +
                                  manifest_ + " --scenario desert --output " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(Contains(r.output, "P = 10 must divide both frontend.mel.n_mels (F = 64)")) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliDataTest, ManifestRowPointingNowhereFails) {
  std::ifstream in(manifest_);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text += "uav/ghost.wav,uav,,nowhere,none\n";
  WriteTextFileAtomic(dir_ / "corpus" / "ghost.csv", text);
  const auto out = dir_ / "mix";
  const auto r = test::RunCommand(Skyear() + " mix --config " + Config() + " --manifest " + (dir_ / "corpus" / "ghost.csv").string() +
                                  " --scenario desert --height 5 --count 2 --out " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(Contains(r.output, "ghost.csv:")) << r.output;
  EXPECT_TRUE(Contains(r.output, "file 'uav/ghost.wav' does not exist")) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliDataTest, BadAudioInputFailsWithNoOutput) {
  test::WriteBytes(dir_ / "notes.wav", "field notes\n");
  const auto out = dir_ / "g.h5";
  const auto r = test::RunCommand(Skyear() + " features --config " + Config() + " --input " + (dir_ / "notes.wav").string() +
                                  " --output " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(Contains(r.output, "notes.wav: not a readable audio file")) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliDataTest, BadAudioInCorpusIsReportedNotFatal) {
  test::WriteBytes(dir_ / "corpus" / "uav" / "broken.wav", "");
  const auto r = test::RunCommand(Skyear() + " corpus --dir " + (dir_ / "corpus").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Contains(r.output, "unreadable: uav/broken.wav")) << r.output;
  EXPECT_TRUE(Contains(r.output, "ambience/desert")) << r.output;
}

// The input recording was overwritten by `features --input X.wav --output X.wav`.
TEST_F(CliDataTest, FeaturesRefuseToWriteOverTheirInput) {
  const fs::path wav = dir_ / "corpus" / "uav" / "synth_quad" / "synth_uav_r000.wav";
  ASSERT_TRUE(fs::exists(wav));
  const auto before = fs::file_size(wav);
  const auto r = test::RunCommand(Skyear() + " features --config " + Config() + " --input " + wav.string() + " --output " +
                                  wav.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(Contains(r.output, "is the input")) << r.output;
  EXPECT_EQ(fs::file_size(wav), before);
}

// Past the file size limit: SIGSEGV in HDF5's exit handler before. Now exit 1 naming the file,
// and nothing under the final name or left as a temporary.
TEST_F(CliDataTest, FeaturesPastTheFileSizeLimitFailCleanly) {
  const fs::path out = dir_ / "limited" / "f.h5";
  const auto r = test::RunCommand("ulimit -f 64; exec " + Skyear() + " --threads 1 features --config " + Config() +
                                  " --manifest " + manifest_ + " --scenario desert --count 64 --output " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(Contains(r.output, "f.h5")) << r.output;
  EXPECT_FALSE(Contains(r.output, "Segmentation")) << r.output;
  EXPECT_FALSE(fs::exists(out));
  if (fs::exists(out.parent_path()))
    EXPECT_TRUE(fs::is_empty(out.parent_path())) << "no temporary file left";
}

// A 16-bit mono WAV of a slow chirp.
void WriteChirpWav(const fs::path& path, int rate, double seconds) {
  const uint32_t frames = static_cast<uint32_t>(seconds * rate), bytes = frames * 2;
  std::string w = "RIFF";
  auto u32 = [&w](uint32_t v) { for (int i = 0; i < 4; ++i) w += static_cast<char>((v >> (8 * i)) & 0xff); };
  auto u16 = [&w](uint16_t v) { w += static_cast<char>(v & 0xff), w += static_cast<char>(v >> 8); };
  u32(36 + bytes), w += "WAVEfmt ", u32(16), u16(1), u16(1), u32(rate), u32(rate * 2), u16(2), u16(16), w += "data", u32(bytes);
  for (uint32_t i = 0; i < frames; ++i) {
    const double t = static_cast<double>(i) / rate;
    u16(static_cast<uint16_t>(static_cast<int16_t>(8000 * std::sin(2 * M_PI * (200 + 20 * t) * t))));
  }
  test::WriteBytes(path, w);
}

// The streamed --input path past the file size limit: with 64 KiB its first reservation fails,
// with 1 MiB a later one, after chunks were written; either way before libhdf5 writes
// anything it could not finish, and nothing is left.
TEST_F(CliDataTest, FeaturesOfAFilePastTheFileSizeLimitFailCleanly) {
  const fs::path out = dir_ / "limited" / "f.h5";
  const fs::path wav = dir_ / "chirp.wav";
  WriteChirpWav(wav, 16000, 90);
  for (const std::string& run : {"ulimit -f 64; exec " + Skyear(), "ulimit -f 1024; exec " + Skyear(),
                                 "ulimit -f 64; exec " + SkyearData(), "ulimit -f 1024; exec " + SkyearData()}) {
    const auto r = test::RunCommand(run + " --threads 1 features --config " + Config() + " --input " + wav.string() +
                                    " --output " + out.string());
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_TRUE(Contains(r.output, "f.h5: cannot reserve")) << r.output;
    EXPECT_FALSE(Contains(r.output, "Segmentation")) << r.output;
    EXPECT_FALSE(fs::exists(out));
    if (fs::exists(out.parent_path())) {
      EXPECT_TRUE(fs::is_empty(out.parent_path())) << "no temporary file left";
    }
  }
}

// skyear-data: the data subcommands from the same definitions, without LibTorch.
TEST(SkyearDataCliTest, HelpVersionAndTheSubcommandsItHas) {
  auto r = test::RunCommand(SkyearData() + " --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* cmd : {"synth-corpus", "corpus", "features"}) EXPECT_TRUE(Contains(r.output, cmd)) << cmd;
  for (const char* cmd : {"mix", "train", "detect"}) EXPECT_FALSE(Contains(r.output, std::string(" ") + cmd + " ")) << cmd;
  r = test::RunCommand(SkyearData() + " --version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(Contains(r.output, "skyear-data 0.")) << r.output;
  r = test::RunCommand(SkyearData() + " mix");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = test::RunCommand(SkyearData() + " features --config " + Config() + " --input /nonexistent.wav --output /tmp/x.h5");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = test::RunCommand(Skyear() + " features --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(Contains(r.output, "`skyear-data features` is the same command without LibTorch")) << r.output;
  r = test::RunCommand(SkyearData() + " features --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_FALSE(Contains(r.output, "without LibTorch's start-up")) << "no pointer to itself: " << r.output;
}

// What the program asks the loader for (its NEEDED entries) and what ldd resolves: no LibTorch,
// c10 or Gloo, so none of LibTorch's ~0.8 s start-up.
TEST(SkyearDataCliTest, ItLinksNoLibTorch) {
  const auto needed = test::RunCommand("readelf -d " + SkyearData() + " | grep NEEDED");
  ASSERT_EQ(needed.exit_code, 0) << needed.output;
  EXPECT_TRUE(Contains(needed.output, "libhdf5")) << needed.output;
  for (const char* lib : {"torch", "c10", "gloo"}) EXPECT_FALSE(Contains(needed.output, lib)) << lib << "\n" << needed.output;
  const auto ldd = test::RunCommand("ldd " + SkyearData());
  ASSERT_EQ(ldd.exit_code, 0) << ldd.output;
  for (const char* lib : {"libtorch", "libc10"}) EXPECT_FALSE(Contains(ldd.output, lib)) << lib << "\n" << ldd.output;
}

// Both modes of `features` print the same store from both programs.
TEST_F(CliDataTest, SkyearDataFeaturesAreSkyearFeatures) {
  const fs::path wav = dir_ / "corpus" / "uav" / "synth_quad" / "synth_uav_r000.wav";
  for (const std::string& mode : {" --input " + wav.string() + " --hop 0.5", " --manifest " + manifest_ + " --scenario desert --count 8"}) {
    std::string lines[2];
    int i = 0;
    for (const std::string& program : {Skyear(), SkyearData()}) {
      const fs::path out = dir_ / ("same" + std::to_string(i) + ".h5");
      const auto r = test::RunCommand(program + " --threads 2 --log-level warn features --config " + Config() + mode +
                                      " --output " + out.string());
      ASSERT_EQ(r.exit_code, 0) << r.output;
      ASSERT_TRUE(fs::exists(out));
      std::string line = r.output;
      for (size_t at; (at = line.find(out.string())) != std::string::npos;) line.replace(at, out.string().size(), "OUT");
      lines[i++] = line;
    }
    EXPECT_EQ(lines[0], lines[1]) << mode;
    EXPECT_TRUE(Contains(lines[0], "clips of [64 x 96]")) << lines[0];
  }
}

TEST_F(CliDataTest, MixThenFeaturesEndToEnd) {
  const auto mix = dir_ / "mix";
  auto r = test::RunCommand(Skyear() + " mix --config " + Config() + " --manifest " + manifest_ +
                            " --scenario desert --height 5 --count 3 --seed 2 --out " + mix.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Contains(r.output, "intensity law")) << "results say which law made them (the default): " << r.output;
  EXPECT_TRUE(Contains(r.output, "seed 2")) << r.output;
  EXPECT_TRUE(fs::exists(mix / "labels.csv"));
  r = test::RunCommand(Skyear() + " features --config " + Config() + " --input " + (mix / "desert_h5_victim_00000.wav").string() +
                       " --output " + (dir_ / "clip.h5").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Contains(r.output, "12 clips of [64 x 96]")) << r.output;
}

}  // namespace
}  // namespace skyear
