// Directions of arrival estimated by another system (a peer such as ODAS, run on the same
// recording) localised by the toolkit's own localiser. Each row of a CSV, a time and a unit
// direction in the array frame (the frame of the array config's mic positions: the body
// frame, x forward, y left, z up), becomes a ray with the UAV pose at that time exactly as
// the Responder's observations do (OrientObservation in runtime/responder.h), and goes
// through the same sky-side test, hypotheses of consistent rays and localiser as in
// `skyear run` (RayLocalization in runtime/search_pipeline.h). The events are those of a
// run (doa, position, no_fix), so `skyear evaluate-flight` scores a peer's directions as it
// scores the toolkit's.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "runtime/pose_log.h"
#include "runtime/search_pipeline.h"

namespace skyear {

struct ExternalDirection {
  int line = 0;   // line of the CSV (for messages and the doa event's note)
  double t = 0;   // seconds on the recording's clock: the pose there makes the ray
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();  // array frame, unit
  // The ray's weight in the localiser (the Responder's quality plays this part); 0: the
  // direction is reported but not used (usable false).
  double weight = 1.0;
};

// The exact headers ReadDirections accepts.
constexpr const char* kDirectionsHeader = "t,x,y,z";
constexpr const char* kWeightedDirectionsHeader = "t,x,y,z,weight";

// Reads a CSV with the header t,x,y,z or t,x,y,z,weight. Throws InputError naming the file,
// the line and the column for a missing or other header, a row with another number of
// fields, a value that is not a finite number, a direction whose length is not within 0.05
// of 1 (it is then normalised: a peer writes a few decimals), a negative weight, or a time
// before the previous row's (several directions may share a time: several sources in one
// frame); and for a file without rows.
std::vector<ExternalDirection> ReadDirections(const std::filesystem::path& csv);

struct DirectionLocalization {
  std::vector<SearchEvent> events;  // doa, then position or no_fix for each ray used, in order
  int refused = 0;                  // usable directions refused (sky-side)
  double localizer_cpu_s = 0;
};

// The directions as rays through RayLocalization with options.consensus and
// options.localizer (the other options are not used). `source` names the directions in
// messages and notes (e.g. the CSV's path). Throws InputError naming the source and the line
// when the pose log has no pose at a direction's time, ConfigError for invalid options.
DirectionLocalization LocalizeDirections(const std::vector<ExternalDirection>& directions, const std::string& source,
                                         const PoseLog& poses, const SearchOptions& options);

}  // namespace skyear
