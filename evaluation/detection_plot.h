// The figure of `skyear detect --plot`: the Sentinel's score timeline with D_th and the
// triggers, and for the first triggers the clip's log-Mel, the model's reconstruction and
// the per-patch error map.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "runtime/exported_model.h"
#include "runtime/sentinel.h"

namespace skyear {

// `input` names the recording in the title; `seconds` is its length; `windows` are the
// Sentinel's scored windows (Sentinel::Decode), `threshold` its D_th. Throws OutputError
// when the PNG cannot be written.
void WriteDetectionPlot(const std::filesystem::path& png, const std::string& input, ExportedModel& model,
                        const std::vector<SentinelWindow>& windows, double threshold,
                        const std::vector<SentinelTrigger>& triggers, double seconds);

}  // namespace skyear
