// Corpus inspection (see corpus_report.h).
#include "datasets/corpus_report.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <set>
#include <sstream>

#include "audio/audio_file.h"
#include "audio/level.h"
#include "core/error.h"
#include "core/parallel.h"

namespace skyear {

CorpusReport InspectCorpus(const Corpus& corpus, const CorpusOptions& options, const CorpusCheckOptions& check,
                           int threads) {
  struct FileResult {
    bool ok = false;
    AudioInfo info;
    std::vector<CorpusProblem> problems;
  };
  std::vector<FileResult> results(corpus.entries.size());
  ParallelFor(static_cast<int64_t>(corpus.entries.size()), threads, [&](int64_t i) {
    const auto& e = corpus.entries[i];
    FileResult& r = results[i];
    try {
      const AudioBuffer audio = ReadAudio(e.path);
      r.ok = true;
      r.info = AudioInfo{audio.sample_rate, audio.channels, audio.frames(), ""};
      const std::vector<float> mono = DownmixToMono(audio);
      const double level = ActiveLevelDbfs(mono.data(), mono.size(), audio.sample_rate, options.active_level);
      if (level < check.silence_dbfs) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "active level %.1f dBFS below %.1f dBFS", level, check.silence_dbfs);
        r.problems.push_back({e.file, "silent", buf});
      }
      size_t clipped = 0;
      for (float v : audio.samples) clipped += std::fabs(v) >= check.clip_level;
      const double frac = static_cast<double>(clipped) / audio.samples.size();
      if (frac > check.clip_fraction) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%.2f%% of samples at |x| >= %.3f", 100 * frac, check.clip_level);
        r.problems.push_back({e.file, "clipping", buf});
      }
    } catch (const Error& ex) {
      r.problems.push_back({e.file, "unreadable", ex.what()});
    }
  });

  CorpusReport report;
  report.origin = corpus.origin;
  std::map<std::string, std::set<std::string>> groups;
  for (size_t i = 0; i < corpus.entries.size(); ++i) {
    const auto& e = corpus.entries[i];
    const FileResult& r = results[i];
    const std::string key = std::string(RoleName(e.role)) + "/" + e.scenario;
    auto& s = report.by_role_scenario[key];
    s.files++;
    report.files++;
    groups[key].insert(RecordingGroup(e, options.split.group_regex));
    for (const auto& p : r.problems) report.problems.push_back(p);
    if (!r.ok) continue;
    const double sec = static_cast<double>(r.info.frames) / r.info.sample_rate;
    s.seconds += sec;
    report.seconds += sec;
    report.files_by_sample_rate[r.info.sample_rate]++;
    report.files_by_channels[r.info.channels]++;
  }
  for (auto& [key, s] : report.by_role_scenario) s.groups = static_cast<int>(groups[key].size());
  return report;
}

std::string CorpusReport::ToText() const {
  std::ostringstream o;
  char buf[256];
  o << "corpus: " << origin << "\n";
  std::snprintf(buf, sizeof buf, "%-22s %7s %10s %10s\n", "role/scenario", "files", "recordings", "seconds");
  o << buf;
  for (const auto& [key, s] : by_role_scenario) {
    std::snprintf(buf, sizeof buf, "%-22s %7d %10d %10.1f\n", key.c_str(), s.files, s.groups, s.seconds);
    o << buf;
  }
  std::snprintf(buf, sizeof buf, "%-22s %7d %10s %10.1f\n", "total", files, "", seconds);
  o << buf;
  o << "sample rates:";
  for (const auto& [sr, n] : files_by_sample_rate) o << " " << sr << " Hz x " << n;
  o << "\nchannels:";
  for (const auto& [c, n] : files_by_channels) o << " " << c << " x " << n;
  o << "\nproblems: " << problems.size() << "\n";
  for (const auto& p : problems) o << "  " << p.kind << ": " << p.file << ": " << p.detail << "\n";
  return o.str();
}

std::string CorpusReport::ToJson() const {
  nlohmann::json j;
  j["origin"] = origin;
  j["files"] = files;
  j["seconds"] = seconds;
  for (const auto& [key, s] : by_role_scenario)
    j["by_role_scenario"][key] = {{"files", s.files}, {"recordings", s.groups}, {"seconds", s.seconds}};
  for (const auto& [sr, n] : files_by_sample_rate) j["files_by_sample_rate"][std::to_string(sr)] = n;
  for (const auto& [c, n] : files_by_channels) j["files_by_channels"][std::to_string(c)] = n;
  j["problems"] = nlohmann::json::array();
  for (const auto& p : problems) j["problems"].push_back({{"file", p.file}, {"kind", p.kind}, {"detail", p.detail}});
  return j.dump(2) + "\n";
}

}  // namespace skyear
