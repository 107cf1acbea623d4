// The metadata of an exported Sentinel model (skyear_meta.json inside the TorchScript
// archive), parsed and validated field by field without torch, so that every check can be
// tested and fuzzed on its own. `skyear export` writes it; ExportedModel::Load reads it.
#pragma once

#include <cstdint>
#include <string>

#include "frontend/frontend_options.h"
#include "runtime/adaptive_score.h"

namespace skyear {

inline constexpr int kExportFormatVersion = 1;
inline constexpr const char* kExportMetadataFile = "skyear_meta.json";

struct ExportMetadata {
  int format_version = 0;
  std::string scenario, score_mode, score_space, config_hash, toolkit_version;
  double mask_ratio = 0, top_k_percent = 0, threshold = 0;
  double norm_mean = 0, norm_std = 1;
  int patch_size = 0;
  int num_patches = 0;       // (n_mels / P) x (n_frames / P)
  int64_t clip_samples = 0;  // n_frames x hop_length
  AdaptiveScoreOptions adaptive;  // what D_th applies to (mode none when the key is absent: older exports)
  std::string score_numerics = "fp32";  // the precision calibration scored in: fp32 | bf16 (fp32 when absent: older exports)
  // The hop calibration slid its clips by: D_th's false-alarm rate and a calibrated k of n hold
  // at this hop (0 when absent: older exports, whose calibration default was 0.5 s).
  double calibration_hop_seconds = 0;
  FrontendOptions frontend;
  std::string json;  // the whole metadata text
};

// Parses `text` (the metadata of the archive named `source`). Throws InputError naming
// `source`, skyear_meta.json and the key for a missing key, a wrong type, a value out of its
// range, or sizes that disagree with the frontend (sample_rate, clip_samples, num_patches,
// the `frontend` summary against `frontend_yaml`).
ExportMetadata ParseExportMetadata(const std::string& text, const std::string& source);

}  // namespace skyear
