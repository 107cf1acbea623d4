// Corpora of noise and victim recordings: a manifest CSV (file,role,scenario,source,licence;
// file relative to the manifest) or a folder scan, scenario filtering, and the seeded
// train/validation split by recording.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "audio/level.h"

namespace skyear {

enum class Role { kUav, kAmbience, kVictim };
const char* RoleName(Role role);
// Throws InputError for anything but uav|ambience|victim.
Role ParseRole(const std::string& name, const std::string& where);

struct CorpusEntry {
  std::filesystem::path path;  // resolved path
  std::string file;            // as written in the manifest (relative)
  Role role = Role::kUav;
  std::string scenario;  // empty: applies to every scenario (UAV, victims)
  std::string source;
  std::string licence;
};

// The entries of one role, in order.
std::vector<CorpusEntry> EntriesOfRole(const std::vector<CorpusEntry>& entries, Role role);

struct Corpus {
  std::string origin;  // manifest path or scanned folder, for provenance
  std::vector<CorpusEntry> entries;

  std::vector<CorpusEntry> OfRole(Role role) const;
  // Entries usable in `scenario`: ambience of that scenario, and UAV/victim rows whose
  // scenario is empty or equal. Throws InputError if the scenario has no ambience or UAV.
  Corpus ForScenario(const std::string& scenario) const;
};

// Parses a manifest. Throws InputError naming the file, line and field for a bad header,
// a wrong column count, an unknown role, or a row pointing to a file that does not exist.
Corpus LoadManifest(const std::filesystem::path& manifest);

// Scans a folder laid out as the dev corpus: <role>/... with ambience under
// ambience/<scenario>/...; audio files by extension (wav, flac, ogg, aiff, ...).
Corpus ScanCorpusFolder(const std::filesystem::path& dir);

// Writes a manifest CSV atomically (file paths relative to the manifest's folder).
void WriteManifest(const std::filesystem::path& manifest, const std::vector<CorpusEntry>& entries);

// Which files belong to one recording: files whose stem, matched against group_regex,
// yields the same first capture group form one group and are kept on one side of the split
// (the dev corpus slices recordings into numbered 1 s files). A stem that does not match is
// its own group.
struct SplitOptions {
  double validation_fraction = 0.3;
  int64_t seed = 0;
  std::string group_regex = "^(.*)[-_][0-9]+_?$";

  template <class V>
  void Visit(V& v) {
    v("validation_fraction", validation_fraction);
    v("seed", seed);
    v("group_regex", group_regex);
  }
  void Validate() const;
};

std::string RecordingGroup(const CorpusEntry& entry, const std::string& group_regex);

// Slice order of two files of one recording: their stems compared with runs of digits taken
// as numbers ("rec_2" before "rec_10", "x_007" with "x_7" by value), ties broken by the text.
bool SliceOrderLess(const CorpusEntry& a, const CorpusEntry& b);

// One recording: the entries of one (role, scenario) stratum whose RecordingGroup is `name`.
struct RecordingGroupMembers {
  std::string stratum;          // "<role>/<scenario>"
  std::string name;             // RecordingGroup(entry, group_regex)
  std::vector<size_t> members;  // indices into the entries, in slice order (SliceOrderLess)
};

// The recording groups of `entries`, in order of each group's first entry. This is the
// grouping SplitByRecording keeps on one side of the split and AudioPool joins.
std::vector<RecordingGroupMembers> GroupByRecording(const std::vector<CorpusEntry>& entries,
                                                    const std::string& group_regex);

struct CorpusSplit {
  std::vector<CorpusEntry> train;
  std::vector<CorpusEntry> validation;
};

// Seeded split by recording group, stratified by (role, scenario): in each stratum the
// groups are ordered by a seeded hash and the first ceil(fraction * groups) go to
// validation (none when a stratum has a single group).
CorpusSplit SplitByRecording(const std::vector<CorpusEntry>& entries, const SplitOptions& options);

// How recordings are prepared before use.
struct CorpusOptions {
  std::string downmix = "mean";  // mean | first: how multi-channel recordings become mono
  double crossfade_seconds = 0.02;  // between consecutive recordings when a segment spans recordings
  // Numbered slices of one recording (the split's recording groups, split.group_regex) are
  // joined in slice order into one continuous recording before pooling and levelled once as
  // a whole, so a drawn segment changes recording only where a joined recording ends. false:
  // every file is its own pooled recording, levelled on its own (the behaviour before).
  bool join_groups = true;
  ActiveLevelOptions active_level;
  SplitOptions split;

  template <class V>
  void Visit(V& v) {
    v("downmix", downmix);
    v("crossfade_seconds", crossfade_seconds);
    v("join_groups", join_groups);
    v("active_level", active_level);
    v("split", split);
  }
  void Validate() const;
};

}  // namespace skyear
