// Tests for datasets/test_audio and test_audio_set on the dev corpus (or the synthetic one
// where the dev recordings are absent, test::AnyCorpus): 12.0 s files, labels
// that agree with the separately rendered components, attenuation by the configured law,
// the SNR mode (victim scaled to an asked victim-span SNR, measured from written WAVs) and
// the lead-in of background before an audio.
#include "datasets/test_audio.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "audio/audio_file.h"
#include "core/error.h"
#include "datasets/data_config.h"
#include "datasets/test_audio_set.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

std::string ReadTextFileForTest(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::vector<std::string>> ReadCsv(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (!line.empty() && line.back() == ',') f.push_back("");
    rows.push_back(f);
  }
  return rows;
}

class TestAudioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = LoadConfig(test::SourceDir() / "configs" / "default.yaml");
    corpus_ = LoadManifest(test::AnyCorpus().manifest);
  }
  // The desert scenario's UAV, ambience and victim pools at 16 kHz, as every generator here uses.
  struct Pools {
    AudioPool uav, amb, victims;
  };
  Pools DesertPools() const {
    const Corpus c = corpus_.ForScenario("desert");
    const auto& co = config_.data.corpus;
    return {AudioPool(c.OfRole(Role::kUav), 16000, co), AudioPool(c.OfRole(Role::kAmbience), 16000, co),
            AudioPool(c.OfRole(Role::kVictim), 16000, co)};
  }
  LoadedConfig config_;
  Corpus corpus_;
};

TEST_F(TestAudioTest, MixedFilesAreTwelveSecondsAndLabelSnrMatchesComponents) {
  test::TempDir out;
  MixRequest r;
  r.scenario = "desert";
  r.height_m = 10;
  r.count = 6;
  r.seed = 3;
  r.out_dir = out.path();
  r.write_components = true;
  WriteTestAudioSet(config_, corpus_, r);
  const auto rows = ReadCsv(out / "labels.csv");
  ASSERT_EQ(rows.size(), 7u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"file", "label", "victim_start_s", "victim_end_s", "distance_m", "snr_db"}));
  for (size_t i = 1; i < rows.size(); ++i) {
    const auto& row = rows[i];
    const AudioBuffer mix = ReadAudio(out / row[0]);
    EXPECT_EQ(mix.sample_rate, 16000);
    EXPECT_DOUBLE_EQ(mix.seconds(), 12.0);
    const std::string stem = fs::path(row[0]).stem().string();
    const AudioBuffer bg = ReadAudio(out / (stem + ".background.wav"));
    const AudioBuffer victim = ReadAudio(out / (stem + ".victim.wav"));
    const double start = std::stod(row[2]), end = std::stod(row[3]);
    EXPECT_NEAR(end - start, 2.0, 1e-4);
    EXPECT_GE(start, 0.0);
    EXPECT_LE(end, 12.0 + 1e-6);
    // Victim energy lies inside the labelled span only.
    const int64_t b = std::llround(start * 16000), e = std::llround(end * 16000);
    for (int64_t k = 0; k < victim.frames(); ++k) {
      if (k < b || k >= e) {
        ASSERT_EQ(victim.samples[k], 0.0f) << row[0] << " sample " << k;
      }
    }
    // SNR re-measured from the written components (mix - background = victim as well).
    std::vector<float> from_mix(mix.samples.size());
    for (size_t k = 0; k < from_mix.size(); ++k) from_mix[k] = mix.samples[k] - bg.samples[k];
    EXPECT_NEAR(SpanSnrDb(victim.samples, bg.samples, b, e), std::stod(row[5]), 0.5) << row[0];
    EXPECT_NEAR(SpanSnrDb(from_mix, bg.samples, b, e), std::stod(row[5]), 0.5) << row[0];
    EXPECT_EQ(row[1], "1");
    EXPECT_EQ(std::stod(row[4]), 10.0);
  }
}

TEST_F(TestAudioTest, VictimFreeAudioHasNoVictimAndEmptyLabels) {
  test::TempDir out;
  MixRequest r;
  r.scenario = "forest";
  r.height_m = 15;
  r.count = 2;
  r.victim_free = true;
  r.out_dir = out.path();
  WriteTestAudioSet(config_, corpus_, r);
  const auto rows = ReadCsv(out / "labels.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][1], "0");
  EXPECT_EQ(rows[1][2], "");
  EXPECT_EQ(rows[1][5], "");
  EXPECT_TRUE(fs::exists(out / "mix.json"));
  EXPECT_TRUE(fs::exists(out / "resolved_config.yaml"));
}

TEST_F(TestAudioTest, SnrFallsByTheLawBetweenHeights) {
  // Same seed, same clips and background: only the distance changes, so the SNR difference
  // between two heights is exactly the closed form of the law (20 alpha log10(d2/d1)).
  const ScenarioConfig desert = config_.LoadScenario("desert");
  const Pools pools = DesertPools();
  const AudioPool &uav = pools.uav, &amb = pools.amb, &victims = pools.victims;
  for (const std::string law : {"amplitude", "intensity"}) {
    ScenarioConfig s = desert;
    s.propagation.law = law;
    const TestAudioGenerator gen(uav, amb, victims, s, 120.0, config_.data.test_audio);
    const TestAudio near = gen.Make(77, 5.0, true), far = gen.Make(77, 20.0, true);
    const double exponent = law == "amplitude" ? 2.0 : 1.0;
    EXPECT_NEAR(near.snr_db - far.snr_db, 20 * exponent * std::log10(4.0), 1e-3) << law;
    EXPECT_EQ(near.victim_files, far.victim_files);
    ASSERT_EQ(near.victim_files.size(), 2u);
    EXPECT_NE(near.victim_files[0], near.victim_files[1]) << "clips come from different recordings";
  }
}

TEST_F(TestAudioTest, VictimSetTooSmallIsAClearError) {
  const Corpus c = corpus_.ForScenario("desert");
  const auto& co = config_.data.corpus;
  const AudioPool uav(c.OfRole(Role::kUav), 16000, co), amb(c.OfRole(Role::kAmbience), 16000, co), none({}, 16000, co);
  const TestAudioGenerator gen(uav, amb, none, config_.LoadScenario("desert"), 120.0, config_.data.test_audio);
  EXPECT_NO_THROW(gen.Make(1, 5.0, false));
  try {
    gen.Make(1, 5.0, true);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 different victim recordings"), std::string::npos);
  }
}

TEST_F(TestAudioTest, MakeAtSnrHitsTheSnrWithMakesClipsAndPosition) {
  const ScenarioConfig desert = config_.LoadScenario("desert");
  const Pools pools = DesertPools();
  const AudioPool &uav = pools.uav, &amb = pools.amb, &victims = pools.victims;
  const TestAudioGenerator gen(uav, amb, victims, desert, 120.0, config_.data.test_audio);
  for (uint64_t seed : {5u, 77u})
    for (double snr : {-20.0, -7.5, 0.0, 12.0}) {
      const TestAudio by_height = gen.Make(seed, 10.0, true), t = gen.MakeAtSnr(seed, snr);
      ASSERT_TRUE(t.has_victim);
      EXPECT_TRUE(t.snr_mode());
      EXPECT_TRUE(std::isnan(t.distance_m));
      EXPECT_EQ(t.target_snr_db, snr);
      EXPECT_FALSE(by_height.snr_mode());
      // Same background, clips and position as Make at that seed; the victim differs by one gain.
      EXPECT_EQ(t.background, by_height.background);
      EXPECT_EQ(t.victim_files, by_height.victim_files);
      EXPECT_EQ(t.victim_start_s, by_height.victim_start_s);
      EXPECT_EQ(t.victim_end_s, by_height.victim_end_s);
      const int64_t b = std::llround(t.victim_start_s * 16000), e = std::llround(t.victim_end_s * 16000);
      EXPECT_NEAR(SpanSnrDb(t.victim, t.background, b, e), snr, 1e-4);
      EXPECT_NEAR(t.snr_db, snr, 1e-4);
      // One gain g = 10^((snr - SNR by height) / 20) maps Make's victim onto this one.
      const double g = std::pow(10.0, (snr - by_height.snr_db) / 20.0);
      double peak = 0;
      for (float v : t.victim) peak = std::max(peak, std::fabs(static_cast<double>(v)));
      for (size_t k = 0; k < t.victim.size(); ++k) ASSERT_NEAR(t.victim[k], g * by_height.victim[k], 1e-5 * peak) << k;
      for (size_t k = 0; k < t.mix.size(); ++k) ASSERT_EQ(t.mix[k], t.background[k] + t.victim[k]);
    }
  // Without a victim it is Make's victim-free audio; a non-finite SNR is refused.
  EXPECT_EQ(gen.MakeAtSnr(9, 0.0, false).mix, gen.Make(9, 1.0, false).mix);
  EXPECT_THROW(gen.MakeAtSnr(9, NAN), ConfigError);
}

// A lead-in (for background-adaptive scores) is victim-free background before the audio, at
// the audio's level; the audio and its victim keep their length, span and SNR.
TEST_F(TestAudioTest, LeadInIsVictimFreeBackgroundBeforeTheAudio) {
  const ScenarioConfig desert = config_.LoadScenario("desert");
  const Pools pools = DesertPools();
  const AudioPool &uav = pools.uav, &amb = pools.amb, &victims = pools.victims;
  const int64_t lead = 20 * 8000;  // 20 windows at the 0.5 s hop
  const TestAudioGenerator plain(uav, amb, victims, desert, 120.0, config_.data.test_audio),
      with_lead(uav, amb, victims, desert, 120.0, config_.data.test_audio, lead);
  EXPECT_EQ(with_lead.lead_in_samples(), lead);
  EXPECT_TRUE(plain.Make(3, 10.0, true).lead_in.empty());
  auto rms_db = [](const std::vector<float>& x, size_t b, size_t e) {
    double p = 0;
    for (size_t i = b; i < e; ++i) p += static_cast<double>(x[i]) * x[i];
    return 10 * std::log10(p / static_cast<double>(e - b) + 1e-30);
  };
  for (uint64_t seed : {4u, 40u, 400u}) {
    const TestAudio t = with_lead.MakeAtSnr(seed, -5.0);
    ASSERT_EQ(static_cast<int64_t>(t.lead_in.size()), lead);
    EXPECT_EQ(t.mix.size(), static_cast<size_t>(12 * 16000));
    EXPECT_GE(t.victim_start_s, 0.0);
    EXPECT_LE(t.victim_end_s, 12.0);
    EXPECT_NEAR(t.snr_db, -5.0, 1e-4);
    // The same levels as the audio's background: within 6 dB (recordings differ; each is
    // levelled to the scenario's level, so a lead-in at another level is a bug).
    EXPECT_NEAR(rms_db(t.lead_in, 0, t.lead_in.size()), rms_db(t.background, 0, t.background.size()), 6.0) << seed;
    // The UAV pieces tile the lead-in and the audio, counted from the audio's first sample:
    // each starts where the last ended, less its crossfade, and names a pool recording.
    ASSERT_FALSE(t.uav_pieces.empty());
    EXPECT_EQ(t.uav_pieces.front().begin, -lead);
    for (size_t i = 1; i < t.uav_pieces.size(); ++i)
      EXPECT_EQ(t.uav_pieces[i].begin, t.uav_pieces[i - 1].begin + t.uav_pieces[i - 1].length - t.uav_pieces[i].fade);
    EXPECT_EQ(t.uav_pieces.back().begin + t.uav_pieces.back().length, static_cast<int64_t>(t.mix.size()));
    for (const auto& piece : t.uav_pieces) EXPECT_LT(piece.recording, uav.size());
  }
  EXPECT_THROW(TestAudioGenerator(uav, amb, victims, desert, 120.0, config_.data.test_audio, -1), ConfigError);
}

TEST_F(TestAudioTest, MixAtSnrWritesComponentsAtTheAskedSnr) {
  test::TempDir out;
  MixRequest r;
  r.scenario = "forest";
  r.snr_db = -6.0;
  r.count = 4;
  r.seed = 11;
  r.out_dir = out.path();
  r.write_components = true;
  const MixSummary s = WriteTestAudioSet(config_, corpus_, r);
  EXPECT_NE(s.describe.find("victim-span SNR -6 dB"), std::string::npos) << s.describe;
  EXPECT_NE(s.describe.find("victim scaled to span SNR; no propagation law"), std::string::npos) << s.describe;
  const auto rows = ReadCsv(out / "labels.csv");
  ASSERT_EQ(rows.size(), 5u);
  for (size_t i = 1; i < rows.size(); ++i) {
    const auto& row = rows[i];
    ASSERT_EQ(row.size(), 6u);
    EXPECT_EQ(row[1], "1");
    EXPECT_EQ(row[4], "") << "no distance in SNR mode";
    EXPECT_NEAR(std::stod(row[5]), -6.0, 1e-3);
    const std::string stem = fs::path(row[0]).stem().string();
    EXPECT_EQ(stem.rfind("forest_snr-6_victim_", 0), 0u) << stem;
    const AudioBuffer mix = ReadAudio(out / row[0]);
    const AudioBuffer bg = ReadAudio(out / (stem + ".background.wav"));
    const AudioBuffer victim = ReadAudio(out / (stem + ".victim.wav"));
    const int64_t b = std::llround(std::stod(row[2]) * 16000), e = std::llround(std::stod(row[3]) * 16000);
    std::vector<float> from_mix(mix.samples.size());
    for (size_t k = 0; k < from_mix.size(); ++k) from_mix[k] = mix.samples[k] - bg.samples[k];
    EXPECT_NEAR(SpanSnrDb(victim.samples, bg.samples, b, e), -6.0, 0.5) << row[0];
    EXPECT_NEAR(SpanSnrDb(from_mix, bg.samples, b, e), -6.0, 0.5) << row[0];
  }
  const std::string mix_json = ReadTextFileForTest(out / "mix.json");
  EXPECT_NE(mix_json.find("\"mode\": \"snr\""), std::string::npos) << mix_json;
  EXPECT_NE(mix_json.find("\"snr_db_target\": -6.0"), std::string::npos) << mix_json;
  EXPECT_EQ(mix_json.find("\"height_m\""), std::string::npos) << mix_json;
}

}  // namespace
}  // namespace skyear
