// Manifest parsing, folder scans and the split by recording (see corpus.h).
#include "datasets/corpus.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "core/csv.h"
#include "core/error.h"
#include "core/files.h"
#include "core/options.h"
#include "core/rng.h"

namespace skyear {
namespace fs = std::filesystem;

const char* RoleName(Role role) {
  switch (role) {
    case Role::kUav: return "uav";
    case Role::kAmbience: return "ambience";
    case Role::kVictim: return "victim";
  }
  return "?";
}

Role ParseRole(const std::string& name, const std::string& where) {
  if (name == "uav") return Role::kUav;
  if (name == "ambience") return Role::kAmbience;
  if (name == "victim") return Role::kVictim;
  throw InputError(where + ": role '" + name + "', expected uav|ambience|victim");
}

std::vector<CorpusEntry> EntriesOfRole(const std::vector<CorpusEntry>& entries, Role role) {
  std::vector<CorpusEntry> out;
  for (const auto& e : entries)
    if (e.role == role) out.push_back(e);
  return out;
}

std::vector<CorpusEntry> Corpus::OfRole(Role role) const { return EntriesOfRole(entries, role); }

Corpus Corpus::ForScenario(const std::string& scenario) const {
  Corpus out;
  out.origin = origin;
  for (const auto& e : entries) {
    const bool any = e.role != Role::kAmbience && e.scenario.empty();
    if (any || e.scenario == scenario) out.entries.push_back(e);
  }
  if (out.OfRole(Role::kAmbience).empty())
    throw InputError(origin + ": no ambience recordings for scenario '" + scenario + "'");
  if (out.OfRole(Role::kUav).empty()) throw InputError(origin + ": no UAV recordings for scenario '" + scenario + "'");
  return out;
}

namespace {

bool IsAudioExtension(std::string ext) {
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  static const std::set<std::string> kExt = {".wav", ".flac", ".ogg", ".oga", ".aif", ".aiff", ".au", ".caf", ".w64", ".mp3", ".opus"};
  return kExt.count(ext) > 0;
}

}  // namespace

Corpus LoadManifest(const fs::path& manifest) {
  std::error_code ec;
  if (!fs::is_regular_file(manifest, ec)) throw InputError(manifest.string() + ": cannot open manifest (not a file)");
  const CsvTable table = ReadCsvFile(manifest);
  Corpus corpus;
  corpus.origin = manifest.string();
  const fs::path base = manifest.parent_path();
  if (table.records.empty()) throw InputError(manifest.string() + ": empty manifest, expected a header line");
  const CsvRecord& header = table.records.front();
  const std::vector<std::string> expected = {"file", "role", "scenario", "source", "licence"};
  if (header.fields != expected) {
    std::string got;
    for (size_t k = 0; k < header.fields.size(); ++k) got += (k ? "," : "") + header.fields[k];
    throw InputError(table.Where(header) + ": header '" + got + "', expected 'file,role,scenario,source,licence'");
  }
  for (size_t r = 1; r < table.records.size(); ++r) {
    const CsvRecord& rec = table.records[r];
    const std::string where = table.Where(rec);
    const auto& f = rec.fields;
    if (f.size() != 5)
      throw InputError(where + ": " + std::to_string(f.size()) + " fields, expected 5 (file,role,scenario,source,licence)");
    CorpusEntry e;
    e.file = f[0];
    if (e.file.empty()) throw InputError(where + ": empty 'file' field");
    e.path = fs::path(e.file).is_absolute() ? fs::path(e.file) : base / e.file;
    e.role = ParseRole(f[1], where);
    e.scenario = f[2];
    e.source = f[3];
    e.licence = f[4];
    if (e.role == Role::kAmbience && e.scenario.empty())
      throw InputError(where + ": ambience row without a scenario ('" + e.file + "')");
    if (!fs::is_regular_file(e.path, ec))
      throw InputError(where + ": file '" + e.file + "' does not exist (looked for " + e.path.string() + ")");
    corpus.entries.push_back(std::move(e));
  }
  if (corpus.entries.empty()) throw InputError(manifest.string() + ": manifest lists no files");
  return corpus;
}

Corpus ScanCorpusFolder(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": not a folder");
  Corpus corpus;
  corpus.origin = dir.string();
  std::vector<fs::path> files;
  for (const auto& it : fs::recursive_directory_iterator(dir))
    if (it.is_regular_file() && IsAudioExtension(it.path().extension().string())) files.push_back(it.path());
  std::sort(files.begin(), files.end());
  for (const auto& p : files) {
    const fs::path rel = fs::relative(p, dir);
    auto part = rel.begin();
    const std::string role_dir = part->string();
    if (role_dir != "uav" && role_dir != "ambience" && role_dir != "victim") continue;
    CorpusEntry e;
    e.path = p;
    e.file = rel.generic_string();
    e.role = ParseRole(role_dir, p.string());
    if (e.role == Role::kAmbience) {
      ++part;
      if (part == rel.end() || std::next(part) == rel.end())
        throw InputError(p.string() + ": ambience files must be under ambience/<scenario>/");
      e.scenario = part->string();
    }
    e.source = "folder scan of " + dir.string();
    corpus.entries.push_back(std::move(e));
  }
  if (corpus.entries.empty())
    throw InputError(dir.string() + ": no audio files under uav/, ambience/<scenario>/ or victim/");
  return corpus;
}

void WriteManifest(const fs::path& manifest, const std::vector<CorpusEntry>& entries) {
  std::ostringstream out;
  out << "file,role,scenario,source,licence\n";
  for (const auto& e : entries)
    out << CsvQuote(e.file) << ',' << RoleName(e.role) << ',' << CsvQuote(e.scenario) << ',' << CsvQuote(e.source)
        << ',' << CsvQuote(e.licence) << '\n';
  WriteTextFileAtomic(manifest, out.str());
}

namespace {

// std::regex backtracks: a quantified group that itself holds an unbounded quantifier, such
// as (a+)+ or (.*)*, takes exponential time on a name that almost matches (18 s on one file
// name). Group names are short and flat, so such patterns are refused rather than timed out.
void RefuseNestedQuantifiers(const std::string& pattern, const std::string& key) {
  std::vector<bool> inner_unbounded;  // per open group: holds an unbounded quantifier
  bool last_group_unbounded = false;  // the group that just closed did
  for (size_t i = 0; i < pattern.size(); ++i) {
    const char c = pattern[i];
    const bool after_group = i > 0 && pattern[i - 1] == ')';
    if (c == '\\') {
      ++i;
      continue;
    }
    if (c == '[') {  // a class: quantifier characters inside are literal
      for (++i; i < pattern.size() && pattern[i] != ']'; ++i)
        if (pattern[i] == '\\') ++i;
      continue;
    }
    const size_t close = c == '{' ? pattern.find('}', i) : std::string::npos;
    const bool open_range = close != std::string::npos && close > i + 1 && pattern[close - 1] == ',';  // {n,}
    const bool unbounded = c == '*' || c == '+' || open_range;
    const bool quantifier = unbounded || c == '?' || c == '{';
    if (quantifier && after_group && last_group_unbounded && (unbounded || c == '{'))
      throw ConfigError(key + ": '" + pattern + "' repeats a group that holds a repetition (such as (a+)+); std::regex "
                        "takes exponential time on it. Expected a flat pattern, e.g. (.+)_[0-9]+$");
    if (unbounded && !inner_unbounded.empty()) inner_unbounded.back() = true;
    if (c == '(') inner_unbounded.push_back(false);
    if (c == ')' && !inner_unbounded.empty()) {
      last_group_unbounded = inner_unbounded.back();
      inner_unbounded.pop_back();
      if (last_group_unbounded && !inner_unbounded.empty()) inner_unbounded.back() = true;
    }
  }
}

}  // namespace

void SplitOptions::Validate() const {
  if (!(validation_fraction >= 0 && validation_fraction < 1))
    throw ConfigError("corpus.split.validation_fraction: expected 0 <= f < 1, got " +
                      std::to_string(validation_fraction));
  RefuseNestedQuantifiers(group_regex, "corpus.split.group_regex");
  try {
    std::regex re(group_regex);
    if (re.mark_count() < 1) throw ConfigError("corpus.split.group_regex: expected one capture group in '" + group_regex + "'");
  } catch (const std::regex_error& e) {
    throw ConfigError("corpus.split.group_regex: invalid regular expression '" + group_regex + "': " + e.what());
  }
}

namespace {

std::string GroupOf(const CorpusEntry& entry, const std::regex& re) {
  const fs::path rel(entry.file);
  const std::string stem = rel.stem().string();
  std::smatch m;
  const std::string key = std::regex_match(stem, m, re) && m.size() > 1 && m[1].length() > 0 ? m[1].str() : stem;
  return (rel.parent_path() / key).generic_string();
}

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// <0, 0, >0 as a sorts before, with or after b, runs of digits compared by value.
int NaturalCompare(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (IsDigit(a[i]) && IsDigit(b[j])) {
      size_t ei = i, ej = j;
      while (ei < a.size() && IsDigit(a[ei])) ++ei;
      while (ej < b.size() && IsDigit(b[ej])) ++ej;
      size_t si = i, sj = j;  // significant digits: leading zeros skipped
      while (si + 1 < ei && a[si] == '0') ++si;
      while (sj + 1 < ej && b[sj] == '0') ++sj;
      if (ei - si != ej - sj) return ei - si < ej - sj ? -1 : 1;
      const int c = a.compare(si, ei - si, b, sj, ej - sj);
      if (c != 0) return c;
      i = ei;
      j = ej;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]) ? -1 : 1;
      ++i;
      ++j;
    }
  }
  if (i < a.size()) return 1;
  if (j < b.size()) return -1;
  return 0;
}

}  // namespace

std::string RecordingGroup(const CorpusEntry& entry, const std::string& group_regex) {
  return GroupOf(entry, std::regex(group_regex));
}

bool SliceOrderLess(const CorpusEntry& a, const CorpusEntry& b) {
  const int c = NaturalCompare(fs::path(a.file).stem().string(), fs::path(b.file).stem().string());
  if (c != 0) return c < 0;
  return a.file < b.file;
}

std::vector<RecordingGroupMembers> GroupByRecording(const std::vector<CorpusEntry>& entries,
                                                    const std::string& group_regex) {
  const std::regex re(group_regex);
  std::vector<RecordingGroupMembers> groups;
  std::map<std::pair<std::string, std::string>, size_t> index;  // (stratum, group) -> position in groups
  for (size_t i = 0; i < entries.size(); ++i) {
    std::string stratum = std::string(RoleName(entries[i].role)) + "/" + entries[i].scenario;
    std::string name = GroupOf(entries[i], re);
    const auto [it, added] = index.try_emplace({stratum, name}, groups.size());
    if (added) groups.push_back({std::move(stratum), std::move(name), {}});
    groups[it->second].members.push_back(i);
  }
  for (auto& g : groups)
    std::stable_sort(g.members.begin(), g.members.end(),
                     [&](size_t a, size_t b) { return SliceOrderLess(entries[a], entries[b]); });
  return groups;
}

CorpusSplit SplitByRecording(const std::vector<CorpusEntry>& entries, const SplitOptions& options) {
  options.Validate();
  // stratum -> group -> entry indices
  std::map<std::string, std::map<std::string, const std::vector<size_t>*>> strata;
  const std::vector<RecordingGroupMembers> groups = GroupByRecording(entries, options.group_regex);
  for (const auto& g : groups) strata[g.stratum][g.name] = &g.members;
  std::vector<bool> is_validation(entries.size(), false);
  for (const auto& [stratum, named] : strata) {
    std::vector<std::pair<uint64_t, const std::vector<size_t>*>> order;
    for (const auto& [name, idx] : named)
      order.push_back({DeriveSeed(static_cast<uint64_t>(options.seed), {HashString(name)}), idx});
    std::sort(order.begin(), order.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    size_t n_val = static_cast<size_t>(std::ceil(options.validation_fraction * order.size() - 1e-9));
    if (order.size() < 2) n_val = 0;
    n_val = std::min(n_val, order.size() - 1);
    for (size_t g = 0; g < n_val; ++g)
      for (size_t i : *order[g].second) is_validation[i] = true;
  }
  CorpusSplit split;
  for (size_t i = 0; i < entries.size(); ++i) (is_validation[i] ? split.validation : split.train).push_back(entries[i]);
  return split;
}

void CorpusOptions::Validate() const {
  RequireOneOf(downmix, {"mean", "first"}, "corpus.downmix");
  if (!(crossfade_seconds >= 0 && crossfade_seconds < 1))
    throw ConfigError("corpus.crossfade_seconds: expected 0 <= s < 1, got " + std::to_string(crossfade_seconds));
  active_level.Validate();
  split.Validate();  // also the grouping that join_groups joins by
}

}  // namespace skyear
