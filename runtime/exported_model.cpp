// Loading exported models (see exported_model.h).
#include "runtime/exported_model.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/options.h"

namespace skyear {
namespace fs = std::filesystem;
using json = nlohmann::json;

ExportedModel ExportedModel::Load(const fs::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(name + ": no such model file");
  const auto size = fs::file_size(path, ec);
  if (size == 0) throw InputError(name + ": empty file, expected a TorchScript archive from `skyear export`");
  {
    std::ifstream in(path, std::ios::binary);
    char magic[4] = {0, 0, 0, 0};
    in.read(magic, 4);
    if (!in || magic[0] != 'P' || magic[1] != 'K' || magic[2] != 3 || magic[3] != 4)
      throw InputError(name + ": not a TorchScript archive (no zip header); expected a model from `skyear export`");
  }
  torch::jit::ExtraFilesMap extra{{kExportMetadataFile, ""}};
  torch::jit::Module module;
  try {
    module = torch::jit::load(name, torch::kCPU, extra);
  } catch (const c10::Error& e) {
    throw InputError(name + ": not a readable TorchScript archive (truncated or not TorchScript): " +
                     e.what_without_backtrace());
  } catch (const std::exception& e) {
    throw InputError(name + ": not a readable TorchScript archive: " + e.what());
  }
  const std::string& text = extra[kExportMetadataFile];
  if (text.empty())
    throw InputError(name + ": a TorchScript archive without " + kExportMetadataFile +
                     " metadata; only models written by `skyear export` can be loaded");
  ExportMetadata m = ParseExportMetadata(text, name);
  for (const char* method : {"forward", "error_map", "logmel", "score_waveform", "reconstruct"})
    if (!module.find_method(method)) throw InputError(name + ": archive lacks the method '" + std::string(method) + "'");
  PrecisionChoice precision =
      ChooseRuntimePrecision(ParseScorePrecision(m.score_numerics, name + ": skyear_meta.json score_numerics"), DetectCpuFeatures());
  if (precision.fallback) spdlog::warn("{}: the Sentinel scores in {}", name, precision.reason);
  else spdlog::info("{}: the Sentinel scores in {}", name, precision.reason);
  return ExportedModel(std::move(module), std::move(m), std::move(precision));
}

void ExportedModel::CheckFrontend(const FrontendOptions& runtime, const std::string& runtime_source) const {
  const std::string mine = OptionsToString(metadata_.frontend), theirs = OptionsToString(runtime);
  if (mine != theirs)
    throw ConfigError(runtime_source + ": frontend differs from the exported model's (" + metadata_.scenario +
                      "):\nmodel:\n" + mine + "runtime:\n" + theirs);
}

// InferenceMode rather than NoGradGuard: no autograd bookkeeping at all (version counters, view
// tracking), which is per operation and so a visible share of a one-pass score on one thread;
// the numbers are the same.
torch::Tensor ExportedModel::Score(const torch::Tensor& logmel) {
  c10::InferenceMode inference;
  PrecisionScope scope(precision_.precision);
  return module_.forward({logmel}).toTensor();
}

torch::Tensor ExportedModel::ErrorMap(const torch::Tensor& logmel) {
  c10::InferenceMode inference;
  PrecisionScope scope(precision_.precision);
  return module_.get_method("error_map")({logmel}).toTensor();
}

torch::Tensor ExportedModel::Reconstruct(const torch::Tensor& logmel) {
  c10::InferenceMode inference;
  PrecisionScope scope(precision_.precision);
  return module_.get_method("reconstruct")({logmel}).toTensor();
}

}  // namespace skyear
