// The `export` subcommand: a thin layer over skyear::ExportModel.
#include <iostream>

#include "apps/commands.h"
#include "export/exporter.h"

namespace skyear {

void RegisterExportCommand(CLI::App& app, GlobalOptions& global) {
  static ExportRequest r;
  static std::string checkpoint, calibration, out;
  auto* e = app.add_subcommand("export", "freeze a calibrated checkpoint into a TorchScript archive with metadata");
  e->add_option("--checkpoint", checkpoint, "training run folder (its best/), or a best/ or last/ folder")->required();
  e->add_option("--calibration", calibration, "calib.json from `skyear calibrate` (default: <run>/calib.json)");
  e->add_option("--out", out, "archive to write, e.g. models/desert.pt")->required();
  e->callback([] {
    r.checkpoint = checkpoint;
    r.calibration = calibration;
    r.out = out;
    const std::string describe = ExportModel(r).describe;  // nothing is printed before it succeeds
    std::cout << "export: wrote " << describe << "\n";
  });
}

}  // namespace skyear
