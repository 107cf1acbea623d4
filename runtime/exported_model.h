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
#include "runtime/score_precision.h"

namespace skyear {

class ExportedModel {
 public:
  static ExportedModel Load(const std::filesystem::path& path);

  const ExportMetadata& metadata() const { return metadata_; }
  // The precision Score, ErrorMap and Reconstruct run at on this CPU: the calibrated one,
  // or fp32 where bf16 was calibrated and the CPU has none (runtime/score_precision.h).
  const PrecisionChoice& precision() const { return precision_; }
  torch::jit::Module& module() { return module_; }

  // Throws ConfigError when the runtime's frontend differs from the one the model was trained
  // and calibrated with (any field).
  void CheckFrontend(const FrontendOptions& runtime, const std::string& runtime_source) const;

  torch::Tensor Score(const torch::Tensor& logmel);     // [B, F, T] -> [B]
  torch::Tensor ErrorMap(const torch::Tensor& logmel);  // [B, F, T] -> [B, N]
  torch::Tensor Reconstruct(const torch::Tensor& logmel);  // [B, F, T] -> [B, F, T] in dB

 private:
  ExportedModel(torch::jit::Module module, ExportMetadata metadata, PrecisionChoice precision)
      : module_(std::move(module)), metadata_(std::move(metadata)), precision_(std::move(precision)) {}
  torch::jit::Module module_;
  ExportMetadata metadata_;
  PrecisionChoice precision_;
};

}  // namespace skyear
