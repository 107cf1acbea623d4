// Inspection of a corpus (`skyear corpus`): files and seconds per role and scenario,
// sample rates and channel counts, recording groups, and problems found (unreadable files,
// silence, clipping).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "datasets/corpus.h"

namespace skyear {

struct CorpusProblem {
  std::string file;
  std::string kind;  // unreadable | silent | clipping
  std::string detail;
};

struct CorpusStratum {
  int files = 0;
  int groups = 0;
  double seconds = 0.0;
};

struct CorpusReport {
  std::string origin;
  int files = 0;
  double seconds = 0.0;
  std::map<std::string, CorpusStratum> by_role_scenario;  // "uav/", "ambience/desert", ...
  std::map<int, int> files_by_sample_rate;
  std::map<int, int> files_by_channels;
  std::vector<CorpusProblem> problems;

  std::string ToText() const;
  std::string ToJson() const;
};

struct CorpusCheckOptions {
  double silence_dbfs = -90.0;      // active level below this: silent
  double clip_level = 0.999;        // |sample| at or above this counts as clipped
  double clip_fraction = 0.001;     // more than this fraction clipped: a problem
};

// Decodes every file (with up to `threads` threads); unreadable files are reported, not thrown.
CorpusReport InspectCorpus(const Corpus& corpus, const CorpusOptions& options, const CorpusCheckOptions& check = {},
                           int threads = 0);

}  // namespace skyear
