// Tests for export/exporter and runtime/exported_model on a tiny model of the synthetic
// corpus: the archive equals the in-memory model within 1e-5 on random and real input, in
// C++ and loaded in Python (python3-torch); its waveform method equals the C++ frontend
// within a tolerance set by log-Mel parity; hostile files are refused with clear errors.
#include "runtime/exported_model.h"

#include <gtest/gtest.h>
#include <torch/script.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "audio/audio_file.h"
#include "calibrate/calibrator.h"
#include "calibrate/mae_detector.h"
#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "frontend/log_mel.h"
#include "tests/test_util.h"
#include "train/checkpoint.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

class ExporterTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const std::string skyear = test::SkyearBinary().string() + " --threads 1 --log-level warn ";
    const std::string cfg = (test::SourceDir() / "configs" / "default.yaml").string();
    const std::string corpus = (dir_->path() / "c" / "manifest.csv").string();
    for (const std::string& cmd :
         {skyear + "synth-corpus --seconds 24 --out " + (dir_->path() / "c").string(),
          skyear + "train --config " + cfg + " --manifest " + corpus + " --scenario desert --model tiny --epochs 1 --seed 2"
                   " --set train.samples_per_epoch=64 --set train.batch_size=32 --set train.validation_samples=32"
                   " --set train.warmup_epochs=1 --out " + Run().string(),
          skyear + "calibrate --checkpoint " + Run().string() + " --config " + cfg + " --manifest " + corpus +
                   " --set calibrate.victims_per_height=2 --set calibrate.victim_free=4 --set calibrate.precision=bf16",
          skyear + "export --checkpoint " + Run().string() + " --out " + Model().string()}) {
      const auto r = test::RunCommand(cmd);
      ASSERT_EQ(r.exit_code, 0) << cmd << "\n" << r.output;
    }
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Run() { return dir_->path() / "run"; }
  static fs::path Model() { return dir_->path() / "models" / "desert.pt"; }

  // The in-memory model the archive was made from, with the calibrated scoring (mode, space,
  // norm and its victim-free statistics).
  static std::unique_ptr<Mae> InMemory() {
    const CalibrationRecord c = ReadCalibration(Run() / "calib.json");
    auto mae = LoadTrainedMae(ReadTrainedModelInfo(Run()), c.scoring());
    if (c.score_norm != "raw") mae->SetScoreStatistics(ToScoreStatistics(c.statistics));
    return mae;
  }
  // Largest difference relative to the score's size (normalised scores of random input are large).
  static double RelativeDiff(const torch::Tensor& a, const torch::Tensor& b) {
    return ((a - b).abs() / b.abs().clamp_min(1.0)).max().item<double>();
  }
  // Real input: the first clips of a synthetic UAV recording.
  static torch::Tensor RealLogMel(const LogMel& frontend, std::vector<float>* waves) {
    const AudioBuffer a = ReadAudio(dir_->path() / "c" / "uav" / "synth_quad" / "synth_uav_r000.wav");
    const int64_t clip = frontend.options().ClipSamples();
    torch::Tensor x = torch::empty({2, frontend.options().mel.n_mels, frontend.options().n_frames});
    for (int i = 0; i < 2; ++i) {
      frontend.ComputeClip(a.samples.data() + i * clip, x.data_ptr<float>() + i * x[0].numel());
      waves->insert(waves->end(), a.samples.begin() + i * clip, a.samples.begin() + (i + 1) * clip);
    }
    return x;
  }

  static test::TempDir* dir_;
};
test::TempDir* ExporterTest::dir_ = nullptr;

TEST_F(ExporterTest, ArchiveEqualsTheInMemoryModelOnRandomAndRealInput) {
  ExportedModel model = ExportedModel::Load(Model());
  auto mae = InMemory();
  const auto& meta = model.metadata();
  EXPECT_EQ(meta.scenario, "desert");
  EXPECT_EQ(meta.format_version, kExportFormatVersion);
  const auto calib = nlohmann::json::parse(ReadTextFile(Run() / "calib.json"));
  EXPECT_DOUBLE_EQ(meta.threshold, calib["threshold"].get<double>());
  // The in-memory model at the precision the archive scores in on this CPU (calibration's).
  const ScorePrecision precision = model.precision().precision;
  auto in_memory = [&](const torch::Tensor& x, bool map) {
    PrecisionScope scope(precision);
    return map ? mae->ErrorMap(x) : mae->Score(x);
  };
  const torch::Tensor random = meta.norm_mean + meta.norm_std * torch::randn({5, 64, 96});
  EXPECT_LE(RelativeDiff(model.Score(random), in_memory(random, false)), 1e-5);
  EXPECT_LE((model.ErrorMap(random) - in_memory(random, true)).abs().max().item<double>(), 1e-5);
  const LogMel frontend(meta.frontend);
  std::vector<float> waves;
  const torch::Tensor real = RealLogMel(frontend, &waves);
  EXPECT_LE(RelativeDiff(model.Score(real), in_memory(real, false)), 1e-5);
  // The archive's own frontend (torch.stft) against the C++ one: log-Mel within 0.01 dB of
  // torchaudio on both sides, so scores agree to ~1e-3 relative, not to 1e-5.
  const torch::Tensor wave = torch::from_blob(waves.data(), {2, frontend.options().ClipSamples()}).clone();
  const torch::Tensor ts_logmel = model.module().get_method("logmel")({wave}).toTensor().slice(2, 0, 96);
  const torch::Tensor above_floor = real > -90.0;
  EXPECT_LE((ts_logmel - real).abs().masked_select(above_floor).max().item<double>(), 0.01);
  torch::Tensor from_wave;
  {
    PrecisionScope scope(model.precision().precision);
    from_wave = model.module().get_method("score_waveform")({wave}).toTensor();
  }
  EXPECT_LE(((from_wave - model.Score(real)).abs() / model.Score(real)).max().item<double>(), 1e-3);
}

TEST_F(ExporterTest, PythonLoadsTheArchiveAndGetsTheSameScores) {
  const std::string python = test::PythonWith({"torch", "numpy"});
  if (python.empty()) GTEST_SKIP() << "python3-torch not installed";
  ExportedModel model = ExportedModel::Load(Model());
  const LogMel frontend(model.metadata().frontend);
  std::vector<float> waves;
  const torch::Tensor real = RealLogMel(frontend, &waves);
  const torch::Tensor x = torch::cat({real, model.metadata().norm_mean + model.metadata().norm_std * torch::randn({3, 64, 96})});
  test::TempDir out;
  test::WriteFloat32File(out / "logmel.f32", std::vector<float>(x.data_ptr<float>(), x.data_ptr<float>() + x.numel()));
  test::WriteFloat32File(out / "wave.f32", waves);
  const auto r = test::RunCommand(python + " " + (test::SourceDir() / "scripts" / "score_exported.py").string() + " " +
                                  Model().string() + " " + (out / "logmel.f32").string() + " " + (out / "wave.f32").string() +
                                  " " + out.path().string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto forward = test::ReadFloat32File(out / "forward.f32");
  const auto error_map = test::ReadFloat32File(out / "error_map.f32");
  const auto from_wave = test::ReadFloat32File(out / "score_waveform.f32");
  const torch::Tensor cpp = model.Score(x), cpp_map = model.ErrorMap(x).contiguous();
  torch::Tensor cpp_wave;
  {
    PrecisionScope scope(model.precision().precision);
    cpp_wave = model.module().get_method("score_waveform")(
        {torch::from_blob(waves.data(), {2, frontend.options().ClipSamples()}).clone()}).toTensor();
  }
  ASSERT_EQ(forward.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(forward[i], cpp[i].item<float>(), 1e-5 * std::max(1.0f, std::abs(cpp[i].item<float>()))) << i;
  ASSERT_EQ(error_map.size(), static_cast<size_t>(cpp_map.numel()));
  for (size_t i = 0; i < error_map.size(); ++i) ASSERT_NEAR(error_map[i], cpp_map.data_ptr<float>()[i], 1e-5) << i;
  for (int i = 0; i < 2; ++i)
    EXPECT_NEAR(from_wave[i], cpp_wave[i].item<float>(), 1e-5 * std::max(1.0f, std::abs(cpp_wave[i].item<float>()))) << i;
  EXPECT_NE(r.output.find("desert"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(ToString(model.precision().precision)), std::string::npos) << r.output;
}

// The first clip of each of up to `count` UAV recordings: the development recordings when
// they are there (real drone noise), else the fixture's synthetic ones.
torch::Tensor RealClips(const LogMel& frontend, int count, std::vector<fs::path>* files) {
  const fs::path dev = test::DevDataDir();
  const fs::path root = dev.empty() ? fs::path() : dev / "uav";
  std::vector<fs::path> found;
  if (!root.empty() && fs::is_directory(root))
    for (const auto& e : fs::recursive_directory_iterator(root))
      if (e.path().extension() == ".wav") found.push_back(e.path());
  std::sort(found.begin(), found.end());
  const int64_t clip = frontend.options().ClipSamples();
  std::vector<torch::Tensor> clips;
  for (const auto& f : found) {
    if (static_cast<int>(clips.size()) == count) break;
    const AudioBuffer a = ReadAudio(f);
    if (a.sample_rate != frontend.options().stft.sample_rate || a.channels != 1 || static_cast<int64_t>(a.samples.size()) < clip) continue;
    torch::Tensor x = torch::empty({1, frontend.options().mel.n_mels, frontend.options().n_frames});
    frontend.ComputeClip(a.samples.data(), x.data_ptr<float>());
    clips.push_back(x);
    files->push_back(f);
  }
  return clips.empty() ? torch::Tensor() : torch::cat(clips);
}

TEST_F(ExporterTest, Bf16ScoresAgreeWithFp32OnRealClipsAndACpuWithoutBf16ScoresInFp32AndSaysSo) {
  ExportedModel model = ExportedModel::Load(Model());
  ASSERT_EQ(model.metadata().score_numerics, "bf16");  // the fixture calibrates with calibrate.precision=bf16
  const LogMel frontend(model.metadata().frontend);
  std::vector<fs::path> files;
  torch::Tensor x = RealClips(frontend, 16, &files);
  if (!x.defined()) {
    std::vector<float> waves;
    x = RealLogMel(frontend, &waves);
    files = {dir_->path() / "c" / "uav" / "synth_quad" / "synth_uav_r000.wav"};
  }
  torch::NoGradGuard no_grad;
  const torch::Tensor fp32 = model.module().forward({x}).toTensor();
  torch::Tensor bf16;
  {
    PrecisionScope scope(ScorePrecision::kBf16);
    bf16 = model.module().forward({x}).toTensor();
  }
  // bf16 keeps 8 bits of mantissa (0.4% per product) and a score averages many errors: on the
  // 6900 calibration windows of the desert `small` model the scores differed by 0.2% in the
  // median and 1.6% at most (docs/calibration.md), so 2% per clip.
  const double worst = ((bf16 - fp32).abs() / fp32.abs().clamp_min(1e-3)).max().item<double>();
  EXPECT_LE(worst, 0.02) << files.size() << " clips";
  EXPECT_GT(worst, 0.0) << "bf16 made no difference at all: was autocast on?";
  // The CLI on a CPU without bf16 (simulated): fp32, with a warning that names why.
  const std::string wav = files.front().string();
  const auto r = test::RunCommand("SKYEAR_CPU_BF16=0 " + test::SkyearBinary().string() + " score --model " + Model().string() +
                                  " --input " + wav);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("scores in fp32: the model was calibrated in bf16"), std::string::npos) << r.output;
  // On a CPU that has none to hide the summary says so instead.
  EXPECT_NE(r.output.find(DetectCpuFeatures().HasBf16Matmul() ? "hidden by SKYEAR_CPU_BF16=0" : "CPU bf16: none"),
            std::string::npos)
      << r.output;
  std::istringstream lines(r.output);
  std::string line;
  double printed = NAN;
  while (std::getline(lines, line)) {  // the line that is a number alone (stdout; the log is on stderr)
    char* end = nullptr;
    const double v = std::strtod(line.c_str(), &end);
    if (!line.empty() && end == line.c_str() + line.size()) printed = v;
  }
  EXPECT_NEAR(printed, fp32[0].item<double>(), 1e-5 * std::max(1.0, std::abs(fp32[0].item<double>()))) << r.output;
  if (DetectCpuFeatures().HasBf16Matmul()) {
    const auto native = test::RunCommand(test::SkyearBinary().string() + " score --model " + Model().string() + " --input " + wav);
    ASSERT_EQ(native.exit_code, 0) << native.output;
    EXPECT_NE(native.output.find("scores in bf16, as calibrated"), std::string::npos) << native.output;
  }
}

void ExpectRefused(const fs::path& file, const std::string& needle) {
  try {
    ExportedModel::Load(file);
    ADD_FAILURE() << file << " was loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
}

TEST_F(ExporterTest, HostileFilesAreRefusedWithClearErrors) {
  test::TempDir d;
  const std::string good = ReadTextFile(Model());
  test::WriteBytes(d / "empty.pt", "");
  ExpectRefused(d / "empty.pt", "empty file");
  test::WriteBytes(d / "truncated.pt", good.substr(0, good.size() / 2));
  ExpectRefused(d / "truncated.pt", "not a readable TorchScript archive");
  std::string noise(4096, '\0');
  Rng rng(1);
  for (auto& c : noise) c = static_cast<char>(rng.Below(256));
  test::WriteBytes(d / "random.pt", noise);
  ExpectRefused(d / "random.pt", "no zip header");
  test::WriteBytes(d / "random_zip.pt", "PK\x03\x04" + noise);
  ExpectRefused(d / "random_zip.pt", "not a readable TorchScript archive");
  // A TorchScript archive without metadata: the training checkpoint itself.
  ExpectRefused(Run() / "best" / "model.pt", "without skyear_meta.json");
  // Newer-format metadata.
  torch::jit::ExtraFilesMap extra{{kExportMetadataFile, ""}};
  auto module = torch::jit::load(Model().string(), torch::kCPU, extra);
  auto meta = nlohmann::json::parse(extra[kExportMetadataFile]);
  meta["format_version"] = kExportFormatVersion + 1;
  module.save((d / "newer.pt").string(), {{kExportMetadataFile, meta.dump()}});
  ExpectRefused(d / "newer.pt", "newer than this runtime reads");
  meta["format_version"] = kExportFormatVersion;
  meta.erase("threshold");
  module.save((d / "no_threshold.pt").string(), {{kExportMetadataFile, meta.dump()}});
  ExpectRefused(d / "no_threshold.pt", "key 'threshold'");
  ExpectRefused(d / "missing.pt", "no such model file");
}

TEST_F(ExporterTest, FrontendThatDisagreesWithTheRuntimeIsAConfigError) {
  ExportedModel model = ExportedModel::Load(Model());
  FrontendOptions runtime = model.metadata().frontend;
  EXPECT_NO_THROW(model.CheckFrontend(runtime, "runtime.yaml"));
  runtime.mel.n_mels = 128;
  EXPECT_THROW(model.CheckFrontend(runtime, "runtime.yaml"), ConfigError);
  runtime = model.metadata().frontend;
  runtime.stft.hop_length = 320;
  EXPECT_THROW(model.CheckFrontend(runtime, "runtime.yaml"), ConfigError);
}

TEST_F(ExporterTest, ExportRefusesAnotherModelsCalibration) {
  test::TempDir d;
  auto calib = nlohmann::json::parse(ReadTextFile(Run() / "calib.json"));
  calib["config_hash"] = "0000000000000000";
  WriteTextFileAtomic(d / "calib.json", calib.dump());
  const auto r = test::RunCommand(test::SkyearBinary().string() + " export --checkpoint " + Run().string() +
                                  " --calibration " + (d / "calib.json").string() + " --out " + (d / "m.pt").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("calibration of another model"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "m.pt"));
}

}  // namespace
}  // namespace skyear
