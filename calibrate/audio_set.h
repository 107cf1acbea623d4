// Labelled test-audio sets for calibration and evaluation, and the data they may use.
//
// Isolation: the set's seeds derive from (seed, purpose, height, victim flag, index), so the
// calibration and evaluation sets never share a seed; background recordings exclude the
// model's training files, and the rest (the held-out background) is split by recording
// group between calibration and evaluation, as the victim recordings are: calibration takes
// the groups that a seeded split reserves for it, evaluation every other recording.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "calibrate/scored_audio.h"
#include "calibrate/window_detector.h"
#include "datasets/corpus.h"
#include "datasets/test_audio.h"

namespace skyear {

struct AudioSetSpec {
  std::string purpose;  // "calibration" | "evaluation"
  uint64_t seed = 0;
  std::vector<double> heights_m;
  int victims_per_height = 0;  // victim audios per height, or per SNR in SNR mode
  int victim_free = 0;
  // SNR mode (evaluation's --snr-db): victim audios at these victim-span SNRs (dB), the
  // victim scaled to the SNR instead of attenuated for a height; heights_m must be empty.
  std::vector<double> snr_db = {};
  // Windows of background before every audio (a lead-in, for background-adaptive scores;
  // LeadInSamples gives its length), 0 for none.
  int lead_in_windows = 0;

  // counts >= 1 (victim-free) and >= 0 (victims), heights > 0, SNRs finite and distinct,
  // not both heights and SNRs
  void Validate() const;
  bool snr_mode() const { return !snr_db.empty(); }
  int total() const {
    return static_cast<int>(snr_mode() ? snr_db.size() : heights_m.size()) * victims_per_height + victim_free;
  }
};

// For each of `windows` windows on the layout, the recording of the piece covering most of
// it (ties: the earlier piece; -1 where no piece does): ScoredAudio::window_recordings.
std::vector<int64_t> WindowRecordings(const std::vector<SegmentPiece>& pieces, const WindowLayout& layout, int64_t windows);

// The generator seed of audio `index` of a set (victim-free audio: height 0).
uint64_t AudioSetSeed(const AudioSetSpec& spec, double height_m, bool victim_free, int index);
// SNR mode: the seed of victim audio `index` at `snr_db` (a stream of its own, so it is no
// height's seed; victim-free audio keeps AudioSetSeed's, the same in both modes).
uint64_t AudioSetSnrSeed(const AudioSetSpec& spec, double snr_db, int index);

// One audio of a set, in generation order: victim audios per height (or per SNR), then the
// victim-free ones. height_m is 0 for victim-free and SNR-mode audio; snr_db is the target
// SNR of an SNR-mode victim audio, NaN otherwise.
struct AudioSetItem {
  uint64_t seed = 0;
  bool has_victim = false;
  double height_m = 0;
  double snr_db = NAN;
  int index = 0;
};
std::vector<AudioSetItem> AudioSetItems(const AudioSetSpec& spec);
// Every seed of a set, in generation order.
std::vector<uint64_t> AudioSetSeeds(const AudioSetSpec& spec);

// Canonical absolute path of a corpus file, for comparing files across manifests.
std::string CanonicalFile(const CorpusEntry& entry);
std::set<std::string> CanonicalFiles(const std::vector<CorpusEntry>& entries);

// Entries whose canonical file is not in `exclude`.
std::vector<CorpusEntry> Excluding(const std::vector<CorpusEntry>& entries, const std::set<std::string>& exclude);

// The held-out background of a scenario: its UAV and ambience recordings minus `training`.
struct BackgroundPools {
  std::vector<CorpusEntry> uav, ambience;
};
// Throws InputError naming `where` when a role has no recording left.
BackgroundPools HeldOutBackground(const Corpus& corpus, const std::set<std::string>& training, const std::string& where);

// The held-out background split by recording group (per role): `fraction` of the groups go
// to calibration, the rest to evaluation. A threshold set at a low false-alarm rate is the
// tail of the background's score distribution, and recording groups differ far more than
// slices of one recording do, so evaluation must measure false alarms on groups that
// calibration did not see. Throws InputError naming `where` when a role has fewer than two
// held-out groups (either share would be empty).
struct BackgroundShares {
  BackgroundPools calibration, evaluation;
};
BackgroundShares SplitHeldOutBackground(const Corpus& corpus, const std::set<std::string>& training, double fraction,
                                        int64_t seed, const std::string& group_regex, const std::string& where);

// The recordings that neither trained nor calibrated a model: the held-out background minus
// `calibration_background`, the victims minus `calibration_victims` (canonical paths). What
// evaluation and `skyear mix --unseen-by` draw from. Throws InputError naming `where` when
// no UAV or ambience recording is left.
struct UnseenPools {
  std::vector<CorpusEntry> uav, ambience, victims;
};
UnseenPools UnseenRecordings(const Corpus& corpus, const std::set<std::string>& training,
                             const std::set<std::string>& calibration_background,
                             const std::set<std::string>& calibration_victims, const std::string& where);

// Entries whose canonical file is in `keep`.
std::vector<CorpusEntry> EntriesIn(const std::vector<CorpusEntry>& entries, const std::set<std::string>& keep);

// The victim recordings reserved for calibration: a seeded split by recording group in
// which `fraction` of the groups go to calibration.
std::vector<CorpusEntry> CalibrationVictims(const std::vector<CorpusEntry>& victims, double fraction, int64_t seed,
                                            const std::string& group_regex);

// Makes every audio of `spec` with `generator` and scores it with each detector: one
// result per detector output, in order (result[k][i] is audio i of AudioSetItems(spec)
// scored by output k). SNR mode makes victim audio with TestAudioGenerator::MakeAtSnr.
std::vector<std::vector<ScoredAudio>> ScoreAudioSet(const TestAudioGenerator& generator, const AudioSetSpec& spec,
                                                    const std::vector<WindowDetector*>& detectors,
                                                    const WindowLayout& layout);

}  // namespace skyear
