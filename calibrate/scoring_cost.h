// What a candidate scoring costs the Sentinel: the floating-point operations of its score
// passes for one window, counted from the model's sizes (the matrix products and attention
// of every pass, which are nearly all of it). Deterministic, so the cost-aware choice of
// calibration (CalibrateOptions::cost_tolerance) is reproducible, unlike a timing.
#pragma once

#include "model/mae_options.h"

namespace skyear {

// GFLOP (multiply and add counted as 2) of one window's score passes: patch embedding of
// every patch, the encoder on the cls token and the visible patches, the decoder on all, the
// prediction head; times MaeSizes::score_passes. Both error views (patch maps and mel
// profiles) come from the same passes, so the norm does not change it.
double ScoreGflopPerWindow(const MaeOptions& options, const MaeSizes& sizes);

}  // namespace skyear
