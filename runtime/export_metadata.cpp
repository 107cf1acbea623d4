// Exported-model metadata (see export_metadata.h).
#include "runtime/export_metadata.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

using json = nlohmann::json;

ExportMetadata ParseExportMetadata(const std::string& text, const std::string& source) {
  const std::string where = source + ": " + kExportMetadataFile;
  ExportMetadata m;
  m.json = text;
  std::string key;
  auto fail = [&](const std::string& expected, const std::string& got) {
    throw InputError(where + " key '" + key + "': expected " + expected + ", got " + got);
  };
  auto finite = [&](const json& j) {
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail("a finite number", "a non-finite one");
    return v;
  };
  auto positive_int = [&](const json& j, int64_t max) {
    if (!j.is_number_integer()) fail("an integer", j.dump());
    const int64_t v = j.get<int64_t>();
    if (v < 1 || v > max) fail("an integer in [1, " + std::to_string(max) + "]", std::to_string(v));
    return v;
  };
  try {
    const json j = json::parse(text);
    if (!j.is_object()) throw InputError(where + ": expected a JSON object");
    key = "format_version";
    if (!j.at(key).is_number_integer()) fail("an integer", j.at(key).dump());
    m.format_version = j.at(key).get<int>();
    if (m.format_version > kExportFormatVersion)
      throw InputError(source + ": metadata format_version " + std::to_string(m.format_version) +
                       " is newer than this runtime reads (" + std::to_string(kExportFormatVersion) + "); update skyear");
    if (m.format_version < 1) throw InputError(source + ": metadata format_version " + std::to_string(m.format_version) + " is not valid");
    key = "scenario", m.scenario = j.at(key).get<std::string>();
    if (m.scenario.empty()) fail("a scenario name", "an empty string");
    key = "score_mode", m.score_mode = j.at(key).get<std::string>();
    if (m.score_mode != "complementary" && m.score_mode != "fixed") fail("complementary or fixed", "'" + m.score_mode + "'");
    key = "score_space", m.score_space = j.at(key).get<std::string>();
    if (m.score_space != "normalized" && m.score_space != "input") fail("normalized or input", "'" + m.score_space + "'");
    key = "config_hash", m.config_hash = j.at(key).get<std::string>();
    key = "toolkit_version", m.toolkit_version = j.at(key).get<std::string>();
    key = "mask_ratio", m.mask_ratio = finite(j.at(key));
    if (!(m.mask_ratio >= 0 && m.mask_ratio < 1)) fail("a ratio in [0, 1)", std::to_string(m.mask_ratio));
    key = "top_k_percent", m.top_k_percent = finite(j.at(key));
    if (!(m.top_k_percent > 0 && m.top_k_percent <= 100)) fail("a percentage in (0, 100]", std::to_string(m.top_k_percent));
    key = "threshold", m.threshold = finite(j.at(key));
    key = "adaptive";
    if (j.contains(key)) m.adaptive = AdaptiveFromJson(j.at(key), where);
    // Exports before the key scored in fp32.
    key = "score_numerics", m.score_numerics = j.value(key, std::string("fp32"));
    if (m.score_numerics != "fp32" && m.score_numerics != "bf16") fail("fp32 or bf16", "'" + m.score_numerics + "'");
    key = "calibration_hop_seconds";
    if (j.contains(key)) {
      m.calibration_hop_seconds = finite(j.at(key));
      if (!(m.calibration_hop_seconds > 0 && m.calibration_hop_seconds <= 3600))
        fail("seconds in (0, 3600]", std::to_string(m.calibration_hop_seconds));
    }
    key = "norm_mean", m.norm_mean = finite(j.at(key));
    key = "norm_std", m.norm_std = finite(j.at(key));
    if (!(m.norm_std > 0)) fail("a standard deviation > 0", std::to_string(m.norm_std));
    key = "frontend_yaml";
    try {
      ReadOptions(LoadYamlText(j.at(key).get<std::string>(), where + " frontend_yaml"), where + " frontend_yaml", m.frontend);
      m.frontend.Validate();
    } catch (const YAML::Exception& e) {
      throw InputError(where + " frontend_yaml is not YAML (" + e.what() + ")");
    } catch (const ConfigError& e) {
      throw InputError(where + " frontend_yaml: " + e.what());
    }
    // The sizes the runtime relies on must be the frontend's own (one place computes them).
    key = "sample_rate";
    if (positive_int(j.at(key), 1'000'000) != m.frontend.stft.sample_rate)
      fail("the frontend's sample rate " + std::to_string(m.frontend.stft.sample_rate), j.at(key).dump());
    key = "clip_samples", m.clip_samples = positive_int(j.at(key), int64_t{1} << 31);
    if (m.clip_samples != m.frontend.ClipSamples())
      fail("the frontend's clip of " + std::to_string(m.frontend.ClipSamples()) + " samples", std::to_string(m.clip_samples));
    key = "patch_size", m.patch_size = static_cast<int>(positive_int(j.at(key), 4096));
    PatchOptions patch;
    patch.size = m.patch_size;
    PatchGrid grid;
    try {
      grid = PatchGrid::From(m.frontend, patch);
    } catch (const ConfigError& e) {
      fail("a patch size that divides the frontend's grid", std::to_string(m.patch_size) + " (" + e.what() + ")");
    }
    key = "num_patches", m.num_patches = static_cast<int>(positive_int(j.at(key), 1 << 24));
    if (m.num_patches != grid.num_patches())
      fail(std::to_string(grid.num_patches()) + " (the frontend's patch grid)", std::to_string(m.num_patches));
    // The human-readable frontend summary must say what frontend_yaml says.
    key = "frontend";
    const json& f = j.at(key);
    if (!f.is_object()) fail("an object", f.dump());
    auto same = [&](const char* name, const json& expected) {
      key = std::string("frontend.") + name;
      if (f.at(name) != expected) fail(expected.dump() + " (as frontend_yaml says)", f.at(name).dump());
    };
    same("sample_rate", m.frontend.stft.sample_rate);
    same("n_fft", m.frontend.stft.n_fft);
    same("hop_length", m.frontend.stft.hop_length);
    same("n_mels", m.frontend.mel.n_mels);
    same("n_frames", m.frontend.n_frames);
  } catch (const json::exception& e) {
    throw InputError(where + " key '" + key + "' missing or malformed (" + e.what() + ")");
  }
  return m;
}

}  // namespace skyear
