// The held-out-corpus rule (see unseen_corpus.h).
#include "evaluation/unseen_corpus.h"

#include "calibrate/audio_set.h"
#include "calibrate/calibrator.h"
#include "core/error.h"
#include "train/checkpoint_state.h"

namespace skyear {

Corpus UnseenCorpus(const Corpus& corpus, const std::string& scenario, const std::filesystem::path& calibration_file,
                    std::string* note) {
  const CalibrationRecord calib = ReadCalibration(calibration_file);
  const TrainedModelInfo model = ReadTrainedModelInfo(calib.checkpoint);
  if (scenario != calib.scenario)
    throw InputError("--unseen-by " + calibration_file.string() + ": a calibration of scenario " + calib.scenario + ", not " + scenario);
  const UnseenPools p = UnseenRecordings(corpus.ForScenario(scenario), TrainingFiles(model), calib.background_files,
                                         calib.victim_files, corpus.origin);
  Corpus out;
  out.origin = corpus.origin;
  for (const auto* pool : {&p.uav, &p.ambience, &p.victims}) out.entries.insert(out.entries.end(), pool->begin(), pool->end());
  *note = "only recordings unseen by " + calib.checkpoint.string() + " and its calibration " + calibration_file.string() + " (" +
          std::to_string(p.uav.size()) + " UAV, " + std::to_string(p.ambience.size()) + " ambience, " +
          std::to_string(p.victims.size()) + " victim)";
  return out;
}

}  // namespace skyear
