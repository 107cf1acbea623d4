// The exporter (`skyear export`): a calibrated checkpoint frozen into one TorchScript
// archive that the runtime and Python (torch.jit.load) load alike. The archive adds to the
// MAE the log-Mel frontend as TorchScript (torch.stft with the same window, the same mel
// filterbank as a buffer), keeps forward, error_map, logmel and score_waveform through
// freezing, and carries skyear_meta.json (see runtime/exported_model.h).
#pragma once

#include <filesystem>
#include <string>

namespace skyear {

struct ExportRequest {
  std::filesystem::path checkpoint;
  std::filesystem::path calibration;  // default: <run>/calib.json
  std::filesystem::path out;          // models/NAME.pt
};

struct ExportResult {
  std::filesystem::path out;
  std::string metadata_json;
  std::string describe;
};

ExportResult ExportModel(const ExportRequest& request);

}  // namespace skyear
