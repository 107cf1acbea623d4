// The held-out-corpus rule: a corpus narrowed to the recordings that neither trained nor
// calibrated a model (its training split and calib.json's recordings removed, compared by
// canonical path), the data `skyear evaluate` and `skyear mix --unseen-by` draw from.
#pragma once

#include <filesystem>
#include <string>

#include "datasets/corpus.h"

namespace skyear {

// The recordings of `scenario` in `corpus` unseen by the model that `calibration_file`
// calibrated and by that calibration. *note says what was kept. Throws InputError when the
// calibration is of another scenario or cannot be read.
Corpus UnseenCorpus(const Corpus& corpus, const std::string& scenario, const std::filesystem::path& calibration_file,
                    std::string* note);

}  // namespace skyear
