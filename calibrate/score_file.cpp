// HDF5 score files (see score_file.h).
#include "calibrate/score_file.h"

#include <hdf5.h>

#include "core/error.h"
#include "core/files.h"
#include "datasets/hdf5_util.h"

namespace skyear {

namespace fs = std::filesystem;

void WriteScoreFile(const fs::path& path, const std::vector<ScoredAudio>& audios, const WindowLayout& layout,
                    double window_overlap, const std::string& provenance) {
  std::vector<double> scores, starts, heights, has_victim, v_start, v_end, snr;
  std::vector<int64_t> audio_of, label, seeds, recording;
  const double needed = window_overlap * layout.ClipSeconds();
  for (size_t i = 0; i < audios.size(); ++i) {
    const auto& a = audios[i];
    seeds.push_back(static_cast<int64_t>(a.seed));
    heights.push_back(a.height_m);
    has_victim.push_back(a.has_victim ? 1 : 0);
    v_start.push_back(a.victim_start_s);
    v_end.push_back(a.victim_end_s);
    snr.push_back(a.snr_db);
    for (size_t w = 0; w < a.window_scores.size(); ++w) {
      scores.push_back(a.window_scores[w]);
      starts.push_back(layout.StartSeconds(static_cast<int64_t>(w)));
      audio_of.push_back(static_cast<int64_t>(i));
      recording.push_back(w < a.window_recordings.size() ? a.window_recordings[w] : -1);
      const double overlap = VictimOverlapSeconds(a, layout, static_cast<int64_t>(w));
      label.push_back(!a.has_victim ? 0 : overlap >= needed - 1e-9 ? 1 : -1);
    }
  }
  AtomicFile out(path);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // failures are reported as OutputError naming the file
  try {
    hdf5::H5Id file = hdf5::CreateInMemory(out.temp_path().string());
    hdf5::WriteVector(file, "/window_score", scores);
    hdf5::WriteVector(file, "/window_start_s", starts);
    hdf5::WriteVector(file, "/window_audio", audio_of);
    hdf5::WriteVector(file, "/window_label", label);  // 1 victim, 0 victim-free, -1 left out (partial/background)
    hdf5::WriteVector(file, "/window_recording", recording);  // UAV recording heard longest, -1 unknown
    hdf5::WriteVector(file, "/audio_seed", seeds);    // uint64 seeds stored bit for bit as int64
    hdf5::WriteVector(file, "/audio_height_m", heights);
    hdf5::WriteVector(file, "/audio_has_victim", has_victim);
    hdf5::WriteVector(file, "/audio_victim_start_s", v_start);
    hdf5::WriteVector(file, "/audio_victim_end_s", v_end);
    hdf5::WriteVector(file, "/audio_snr_db", snr);
    hdf5::WriteAttr(file, "clip_seconds", layout.ClipSeconds());
    hdf5::WriteAttr(file, "hop_seconds", static_cast<double>(layout.hop_samples) / layout.sample_rate);
    hdf5::WriteAttr(file, "provenance", provenance);
    hdf5::WriteImageAndClose(file, out.temp_path().string(), path.string());
  } catch (const OutputError& e) {
    const std::string inner = StripErrorKind(e.what());
    if (inner.rfind(path.string(), 0) == 0) throw;
    throw OutputError(path.string() + ": " + inner);
  }
  out.Commit();
}

}  // namespace skyear
