// The exporter (see exporter.h).
#include "export/exporter.h"

#include <spdlog/spdlog.h>
#include <torch/script.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "calibrate/calibrator.h"
#include "calibrate/mae_detector.h"
#include "core/error.h"
#include "core/files.h"
#include "core/options.h"
#include "frontend/log_mel.h"
#include "runtime/exported_model.h"
#include "skyear/version.h"
#include "train/checkpoint.h"

namespace skyear {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// The frontend as TorchScript, numerically as frontend/log_mel (torchaudio's MelSpectrogram
// + AmplitudeToDB): the window is already centred in n_fft, so win_length = n_fft here.
// The reconstruction the score passes make, in dB like the input: each patch from the pass
// that masks it (every patch when rho = 0), de-normalised with the target patch's own mean
// and variance when the model predicts per-patch-normalised pixels (norm_pix_loss), then the
// input scaling.
std::string ReconstructSource(const MaeSizes& z, bool norm_pix_loss) {
  std::ostringstream s;
  const bool all_visible = z.len_keep == z.num_patches;
  s << "def reconstruct(self, imgs: Tensor) -> Tensor:\n"
    << "    B = imgs.size(0)\n"
    << "    target = self.patchify((imgs - self.norm_mean) / self.norm_std)\n"
    << "    mean = target.mean(-1, True)\n"
    << "    var = target.var(-1, True, True)\n"
    << "    total = torch.zeros_like(target)\n"
    << "    count = torch.zeros([B, " << z.num_patches << ", 1], dtype=imgs.dtype)\n"
    << "    for j in range(" << z.score_passes << "):\n"
    << "        errors, mask, pred = self.run(imgs, self.score_noise[j].unsqueeze(0).expand(B, " << z.num_patches << "))\n";
  if (all_visible) s << "        mask = torch.ones_like(mask)\n";
  s << "        total = total + pred * mask.unsqueeze(-1)\n"
    << "        count = count + mask.unsqueeze(-1)\n"
    << (norm_pix_loss ? "    pixels = total / count.clamp_min(1.0) * torch.sqrt(var + 1e-06) + mean\n"
                      : "    pixels = total / count.clamp_min(1.0)\n")
    << "    return self.unpatchify(pixels) * self.norm_std + self.norm_mean\n\n";
  return s.str();
}

std::string FrontendSource(const FrontendOptions& f) {
  std::ostringstream s;
  const bool power2 = f.mel.power == 2.0;
  s << "def logmel(self, wave: Tensor) -> Tensor:\n"
    << "    spec = torch.stft(wave, " << f.stft.n_fft << ", hop_length=" << f.stft.hop_length << ", win_length=" << f.stft.n_fft
    << ", window=self.stft_window, center=" << (f.stft.center ? "True" : "False") << ", pad_mode=\"" << f.stft.pad_mode
    << "\", normalized=False, onesided=True, return_complex=True)\n"
    << "    power = spec.abs()\n";
  if (power2) s << "    power = power * power\n";
  char amin[64];
  std::snprintf(amin, sizeof amin, "%.17g", f.amin);
  s << "    mel = torch.matmul(power.transpose(1, 2), self.mel_fb).transpose(1, 2)\n"
    << "    return " << (power2 ? "10.0" : "20.0") << " * torch.log10(torch.clamp(mel, min=" << amin << "))\n\n";
  s << "def score_waveform(self, wave: Tensor) -> Tensor:\n"
    << "    return self.forward(self.logmel(wave)[:, :, :" << f.n_frames << "])\n";
  return s.str();
}

}  // namespace

ExportResult ExportModel(const ExportRequest& request) {
  if (request.out.empty()) throw ConfigError("--out: expected the model file to write (e.g. models/desert.pt)");
  const TrainedModelInfo info = ReadTrainedModelInfo(request.checkpoint);
  const fs::path calib_file = request.calibration.empty() ? info.run_dir / "calib.json" : request.calibration;
  const CalibrationRecord calib = ReadCalibration(calib_file);
  if (calib.scenario != info.scenario.name)
    throw InputError(calib_file.string() + ": calibration of scenario " + calib.scenario + ", but " +
                     info.weights_dir.string() + " is a model of scenario " + info.scenario.name);
  if (calib.config_hash != info.state.config_hash)
    throw InputError(calib_file.string() + ": calibration of another model (config hash " + calib.config_hash + ", " +
                     info.weights_dir.string() + " has " + info.state.config_hash + ")");

  auto mae = LoadTrainedMae(info, calib.scoring());
  if (calib.score_norm != "raw") mae->SetScoreStatistics(ToScoreStatistics(calib.statistics));
  torch::jit::Module module = mae->module().clone();
  const LogMel frontend(info.frontend);
  const auto& fb = frontend.filterbank();
  module.register_buffer("stft_window", torch::tensor(frontend.window()));
  module.register_buffer("mel_fb", torch::tensor(fb.Dense()).reshape({fb.num_bins(), fb.num_mels()}));
  module.define(FrontendSource(info.frontend) + "\n" + ReconstructSource(mae->sizes(), mae->options().norm_pix_loss));
  module.eval();
  torch::jit::Module frozen =
      torch::jit::freeze(module, std::vector<std::string>{"error_map", "logmel", "score_waveform", "reconstruct"}, /*optimize_numerics=*/false);

  const json calib_json = json::parse(ReadTextFile(calib_file));
  json meta;
  meta["format_version"] = kExportFormatVersion;
  meta["toolkit_version"] = SKYEAR_VERSION;
  meta["scenario"] = info.scenario.name;
  meta["model_preset"] = info.model_preset;
  meta["mask_ratio"] = info.model.mask_ratio;
  meta["score_mask_ratio"] = calib.score_mask_ratio;  // the score masks' rho (the training rho unless calibration chose another)
  meta["score_mask_shape"] = calib.score_mask_shape;  // and shape (MaeOptions::score_mask_shape)
  meta["top_k_percent"] = info.model.top_k_percent;
  meta["score_mode"] = calib.score_mode;
  meta["score_space"] = calib.score_space;
  meta["score_norm"] = calib.score_norm;  // the statistics are the frozen score_center/scale/precision
  meta["threshold"] = calib.threshold;
  meta["score_numerics"] = ToString(calib.precision);  // D_th was set on scores of this precision
  // The Sentinel compares D_th with this adaptive score of D_re, as calibration did.
  meta["adaptive"] = AdaptiveToJson(calib.adaptive);
  meta["calibration_hop_seconds"] = calib.hop_seconds;  // the Sentinel's default hop: D_th's rate holds at it
  meta["config_hash"] = info.state.config_hash;
  meta["norm_mean"] = info.state.norm_mean;
  meta["norm_std"] = info.state.norm_std;
  meta["patch_size"] = info.patch.size;
  meta["num_patches"] = mae->sizes().num_patches;
  meta["clip_samples"] = info.frontend.ClipSamples();
  meta["sample_rate"] = info.frontend.stft.sample_rate;
  meta["frontend_yaml"] = OptionsToString(info.frontend);
  meta["frontend"] = {{"sample_rate", info.frontend.stft.sample_rate}, {"n_fft", info.frontend.stft.n_fft},
                      {"win_length", info.frontend.stft.win_length}, {"hop_length", info.frontend.stft.hop_length},
                      {"center", info.frontend.stft.center},         {"pad_mode", info.frontend.stft.pad_mode},
                      {"n_mels", info.frontend.mel.n_mels},          {"f_min", info.frontend.mel.f_min},
                      {"f_max", info.frontend.mel.ResolvedFMax(info.frontend.stft.sample_rate)},
                      {"mel_scale", info.frontend.mel.mel_scale},    {"norm", info.frontend.mel.norm},
                      {"power", info.frontend.mel.power},            {"amin", info.frontend.amin},
                      {"n_frames", info.frontend.n_frames}};
  json summary = json::object();
  for (const char* key : {"policy", "policy_detail", "auc", "pauc", "pauc_max_fpr", "tpr", "fpr", "balanced_accuracy",
                          "false_alarms_per_hour", "detection_rate_by_height", "detection_rate_by_snr_db",
                          "window_auc_by_snr_db", "propagation", "counts", "scoring_auc"})
    if (calib_json.contains(key)) summary[key] = calib_json[key];
  meta["calibration"] = summary;
  meta["checkpoint"] = fs::absolute(info.weights_dir).lexically_normal().string();
  meta["calibration_file"] = fs::absolute(calib_file).lexically_normal().string();

  if (!request.out.parent_path().empty()) EnsureDirectory(request.out.parent_path());
  AtomicFile out(request.out);
  {
    // Built in memory and written with a checked stream: LibTorch writing to a failing file
    // throws again from its writer's destructor, which terminates the process.
    std::ostringstream archive;
    frozen.save(archive, {{kExportMetadataFile, meta.dump(2)}});
    const std::string bytes = archive.str();
    WriteBytes(out.temp_path(), bytes.data(), bytes.size(), request.out.string(), "the model archive");
  }

  // Parity before the file is put in place: the archive as loaded equals the in-memory model.
  ExportedModel loaded = ExportedModel::Load(out.temp_path());
  torch::manual_seed(0);
  const torch::Tensor x =
      info.state.norm_mean + info.state.norm_std * torch::randn({4, info.frontend.mel.n_mels, info.frontend.n_frames});
  // At the precision the runtime will score in on this CPU (the calibrated one).
  torch::Tensor reference;
  {
    PrecisionScope scope(loaded.precision().precision);
    reference = mae->Score(x);
  }
  // Relative to the score's size: a normalised score of random input can be large.
  const double diff = ((loaded.Score(x) - reference).abs() / reference.abs().clamp_min(1.0)).max().item<double>();
  if (!(diff <= 1e-5)) throw OutputError(request.out.string() + ": exported scores differ from the model's by " + std::to_string(diff));
  out.Commit();

  ExportResult result;
  result.out = request.out;
  result.metadata_json = meta.dump(2);
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s (scenario %s, rho %.3f, %s %s masks at rho %.2f, %s space, %s norm, adaptive %s, D_th %.4f from %s; max "
                "relative score difference %.2g)",
                request.out.string().c_str(), info.scenario.name.c_str(), info.model.mask_ratio, calib.score_mode.c_str(),
                calib.score_mask_shape.c_str(), calib.score_mask_ratio, calib.score_space.c_str(), calib.score_norm.c_str(), calib.adaptive.mode.c_str(),
                calib.threshold, calib_file.string().c_str(), diff);
  result.describe = buf;
  return result;
}

}  // namespace skyear
