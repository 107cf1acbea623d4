// The window scores of a scored test-audio set as an HDF5 file (calibration's
// calib_scores.h5, evaluation's scores/*.h5): every window's score, start, label and UAV recording, and
// every audio's seed, label, victim span and SNR, so thresholds can be re-derived and
// compared offline without scoring again.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "calibrate/scored_audio.h"

namespace skyear {

// Written atomically (temporary file, then rename). Window labels: 1 victim (at least
// `window_overlap` of the clip inside the span), 0 victim-free audio, -1 left out (partial
// overlap, or the background of victim audio). Throws OutputError naming the file.
void WriteScoreFile(const std::filesystem::path& path, const std::vector<ScoredAudio>& audios, const WindowLayout& layout,
                    double window_overlap, const std::string& provenance);

}  // namespace skyear
