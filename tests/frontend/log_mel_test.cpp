// Tests for frontend/log_mel: parity with torchaudio MelSpectrogram + AmplitudeToDB.
//   Golden: tests/fixtures/logmel/ (made by scripts/make_logmel_fixture.py, see its README).
//   Live:   the same comparison against Debian's python3-torchaudio on fresh random input,
//           run when it is installed (CI installs it).
// Tolerance: 0.01 dB wherever the reference power is above amin (10 log10(amin) dB).
#include "frontend/log_mel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

constexpr double kToleranceDb = 0.01;

struct Case {
  std::string name;
  FrontendOptions options;
  int64_t frames = 0;
};

std::vector<Case> ReadCases() {
  std::ifstream in(test::FixtureDir() / "logmel" / "cases.txt");
  std::vector<Case> cases;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    Case c;
    FrontendOptions& o = c.options;
    int center;
    s >> c.name >> o.stft.sample_rate >> o.stft.n_fft >> o.stft.win_length >> o.stft.hop_length >> o.mel.n_mels >>
        o.mel.f_min >> o.mel.f_max >> o.mel.mel_scale >> o.mel.norm >> center >> o.stft.pad_mode >> c.frames;
    o.stft.center = center != 0;
    cases.push_back(c);
  }
  return cases;
}

// Max |ours - ref| over cells whose reference is above the amin floor.
double MaxErrorAboveFloor(const std::vector<float>& ours, const std::vector<float>& ref, double amin, int* compared) {
  const double floor_db = 10 * std::log10(amin) + 1e-3;
  double worst = 0;
  *compared = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    if (ref[i] <= floor_db) continue;
    ++*compared;
    worst = std::max(worst, std::fabs(static_cast<double>(ours[i]) - ref[i]));
  }
  return worst;
}

TEST(LogMelTest, GoldenParityWithTorchaudio) {
  const auto cases = ReadCases();
  ASSERT_EQ(cases.size(), 3u) << "fixture cases.txt";
  const auto wave = test::ReadFloat32File(test::FixtureDir() / "logmel" / "input.f32");
  ASSERT_EQ(wave.size(), 8000u);
  for (const auto& c : cases) {
    const LogMel frontend(c.options);
    int64_t frames = 0;
    const auto ours = frontend.Compute(wave.data(), static_cast<int64_t>(wave.size()), &frames);
    ASSERT_EQ(frames, c.frames) << c.name;
    const auto ref = test::ReadFloat32File(test::FixtureDir() / "logmel" / (c.name + ".f32"));
    ASSERT_EQ(ours.size(), ref.size()) << c.name;
    int compared = 0;
    EXPECT_LE(MaxErrorAboveFloor(ours, ref, c.options.amin, &compared), kToleranceDb) << c.name;
    EXPECT_GT(compared, static_cast<int>(ref.size() * 9 / 10)) << c.name;
  }
}

TEST(LogMelTest, LiveParityWithTorchaudioOnRandomInput) {
  const std::string python = test::PythonWith({"torch", "torchaudio", "numpy"});
  if (python.empty()) GTEST_SKIP() << "python3-torchaudio not installed";
  struct Params {
    int n_fft, win, hop, n_mels;
    double f_min, f_max;
    const char* scale;
    const char* norm;
    bool center;
  };
  const Params params[] = {{512, 400, 160, 64, 0, 8000, "htk", "none", true},
                           {512, 512, 128, 96, 125, 7500, "slaney", "slaney", true},
                           {1024, 800, 256, 128, 0, 8000, "slaney", "none", true},
                           {400, 320, 160, 48, 60, 6000, "htk", "slaney", false}};
  test::TempDir dir;
  Rng rng(99);
  for (const auto& p : params) {
    // 1.3 s of noise with a random-level sweep on top, so the dynamic range is realistic.
    std::vector<float> x(20800);
    const double level = std::pow(10.0, rng.Uniform(-4, -1));
    for (size_t i = 0; i < x.size(); ++i)
      x[i] = static_cast<float>(level * (rng.Normal() + 3 * std::sin(2 * M_PI * (300 + 2000.0 * i / x.size()) * i / 16000)));
    test::WriteFloat32File(dir / "in.f32", x);
    FrontendOptions o;
    o.stft.n_fft = p.n_fft;
    o.stft.win_length = p.win;
    o.stft.hop_length = p.hop;
    o.stft.center = p.center;
    o.mel.n_mels = p.n_mels;
    o.mel.f_min = p.f_min;
    o.mel.f_max = p.f_max;
    o.mel.mel_scale = p.scale;
    o.mel.norm = p.norm;
    std::ostringstream cmd;
    cmd << python << " " << (test::SourceDir() / "scripts" / "torchaudio_logmel.py") << " " << (dir / "in.f32") << " "
        << (dir / "out.f32") << " 16000 " << p.n_fft << " " << p.win << " " << p.hop << " " << p.n_mels << " "
        << p.f_min << " " << p.f_max << " " << p.scale << " " << p.norm << " " << (p.center ? 1 : 0) << " reflect 1e-10";
    const auto r = test::RunCommand(cmd.str());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const LogMel frontend(o);
    int64_t frames = 0;
    const auto ours = frontend.Compute(x.data(), static_cast<int64_t>(x.size()), &frames);
    EXPECT_EQ(std::to_string(frames) + "\n", r.output);
    const auto ref = test::ReadFloat32File(dir / "out.f32");
    ASSERT_EQ(ours.size(), ref.size());
    int compared = 0;
    EXPECT_LE(MaxErrorAboveFloor(ours, ref, o.amin, &compared), kToleranceDb) << p.scale << " n_fft " << p.n_fft;
  }
}

TEST(LogMelTest, ClipIsTheFirstNFramesOfTheCentredStft) {
  const FrontendOptions o;  // 96 frames, hop 160 -> 15360 samples
  EXPECT_EQ(o.ClipSamples(), 15360);
  EXPECT_DOUBLE_EQ(o.ClipSeconds(), 0.96);
  EXPECT_EQ(o.NumFrames(o.ClipSamples()), 97);
  Rng rng(5);
  std::vector<float> x(o.ClipSamples());
  for (auto& v : x) v = static_cast<float>(0.1 * rng.Normal());
  const LogMel frontend(o);
  int64_t frames = 0;
  const auto full = frontend.Compute(x.data(), static_cast<int64_t>(x.size()), &frames);
  const auto clip = frontend.ComputeClip(x.data());
  ASSERT_EQ(clip.size(), static_cast<size_t>(64 * 96));
  for (int m = 0; m < 64; ++m)
    for (int t = 0; t < 96; ++t) ASSERT_EQ(clip[m * 96 + t], full[m * frames + t]) << m << "," << t;
}

TEST(LogMelTest, SilenceSitsAtTheAminFloorAndToneAtItsBand) {
  FrontendOptions o;
  const LogMel frontend(o);
  std::vector<float> silence(o.ClipSamples(), 0.0f);
  for (float v : frontend.ComputeClip(silence.data())) ASSERT_FLOAT_EQ(v, -100.0f);
  std::vector<float> tone(o.ClipSamples());
  for (size_t i = 0; i < tone.size(); ++i) tone[i] = static_cast<float>(0.5 * std::sin(2 * M_PI * 1000.0 * i / 16000));
  const auto y = frontend.ComputeClip(tone.data());
  int best = 0;
  for (int m = 1; m < 64; ++m)
    if (y[m * 96 + 48] > y[best * 96 + 48]) best = m;
  // The HTK mel centre nearest 1 kHz over 0-8 kHz with 64 bands is band 21 (999.6 Hz).
  EXPECT_NEAR(best, 21, 1);
}

TEST(LogMelTest, TooShortInputIsAnError) {
  const LogMel frontend(FrontendOptions{});
  std::vector<float> x(100, 0.0f);
  EXPECT_THROW(frontend.Compute(x.data(), 100, nullptr), InputError);
}

}  // namespace
}  // namespace skyear
