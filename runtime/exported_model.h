// The exported Sentinel model as the runtime loads it: a frozen TorchScript archive with a
// JSON metadata extra file (skyear_meta.json). Loading refuses, with an InputError naming
// the file and what is wrong, anything that is not such an archive: an empty, truncated or
// random file, a zip that is not TorchScript, missing or newer-format metadata.
//
// Methods of the archive: forward(logmel [B, F, T]) -> D_re [B]; error_map(logmel) -> [B, N];
// logmel(wave [B, samples]) -> [B, F, frames]; score_waveform(wave [B, clip samples]) -> [B];
// reconstruct(logmel) -> [B, F, T] the score passes' reconstruction in dB.
#pragma once

#include <torch/script.h>

#include <filesystem>
#include <string>

#include "frontend/frontend_options.h"
#include "runtime/export_metadata.h"

namespace skyear {

class ExportedModel {
 public:
  static ExportedModel Load(const std::filesystem::path& path);

  const ExportMetadata& metadata() const { return metadata_; }
  torch::jit::Module& module() { return module_; }

  // Throws ConfigError when the runtime's frontend differs from the one the model was trained
  // and calibrated with (any field).
  void CheckFrontend(const FrontendOptions& runtime, const std::string& runtime_source) const;

  torch::Tensor Score(const torch::Tensor& logmel);     // [B, F, T] -> [B]
  torch::Tensor ErrorMap(const torch::Tensor& logmel);  // [B, F, T] -> [B, N]
  torch::Tensor Reconstruct(const torch::Tensor& logmel);  // [B, F, T] -> [B, F, T] in dB

 private:
  ExportedModel(torch::jit::Module module, ExportMetadata metadata)
      : module_(std::move(module)), metadata_(std::move(metadata)) {}
  torch::jit::Module module_;
  ExportMetadata metadata_;
};

}  // namespace skyear
