// A search-and-rescue scenario (configs/scenarios/): source levels, propagation law,
// flight heights, and the paper's threshold for reference.
#pragma once

#include <string>
#include <vector>

#include "audio/level.h"

namespace skyear {

struct SourceLevels {
  double uav_db_spl = 75.0;        // UAV ego-noise at the array
  double ambience_db_spl = 25.0;   // scenario ambience
  double victim_db_spl = 120.0;    // victim at the propagation reference distance (1 m)

  template <class V>
  void Visit(V& v) {
    v("uav_db_spl", uav_db_spl);
    v("ambience_db_spl", ambience_db_spl);
    v("victim_db_spl", victim_db_spl);
  }
};

struct ScenarioConfig {
  std::string name;
  SourceLevels levels;
  PropagationOptions propagation;
  std::vector<double> heights_m;
  double paper_threshold = 0.0;  // the paper's D_th, for reference only; calibration decides

  template <class V>
  void Visit(V& v) {
    v("name", name);
    v("levels", levels);
    v("propagation", propagation);
    v("heights_m", heights_m);
    v("paper_threshold", paper_threshold);
  }
  void Validate() const;
};

}  // namespace skyear
