// Directions from another DoA system through the toolkit's localiser (see
// direction_localization.h).
#include "evaluation/direction_localization.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "core/csv.h"
#include "core/error.h"
#include "core/resources.h"
#include "runtime/responder.h"

namespace skyear {
namespace {

constexpr const char* kColumns[5] = {"t", "x", "y", "z", "weight"};
constexpr double kUnitTolerance = 0.05;

std::string Number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

std::string Joined(const std::vector<std::string>& fields) {
  std::string s;
  for (size_t i = 0; i < fields.size(); ++i) s += (i ? "," : "") + fields[i];
  return s;
}

}  // namespace

std::vector<ExternalDirection> ReadDirections(const std::filesystem::path& csv) {
  const CsvTable table = ReadCsvFile(csv);
  const std::string file = csv.string();
  if (table.records.empty())
    throw InputError(file + ": empty; expected the header " + kDirectionsHeader + " (or " + kWeightedDirectionsHeader +
                     ") and a row per direction");
  const CsvRecord& header = table.records.front();
  std::vector<std::string> names;
  for (const std::string& f : header.fields) {
    const size_t b = f.find_first_not_of(" \t"), e = f.find_last_not_of(" \t");
    names.push_back(b == std::string::npos ? "" : f.substr(b, e - b + 1));
  }
  const std::string got = Joined(names);
  if (got != kDirectionsHeader && got != kWeightedDirectionsHeader)
    throw InputError(table.Where(header) + ": header '" + got + "': expected '" + kDirectionsHeader + "' or '" +
                     kWeightedDirectionsHeader + "' (time in s, unit direction in the array frame, optional weight >= 0)");
  const size_t columns = names.size();
  std::vector<ExternalDirection> out;
  for (size_t r = 1; r < table.records.size(); ++r) {
    const CsvRecord& rec = table.records[r];
    const std::string where = table.Where(rec);
    if (rec.fields.size() != columns)
      throw InputError(where + ": " + std::to_string(rec.fields.size()) + " field(s), expected " + std::to_string(columns) +
                       " (" + got + ")");
    double v[5] = {0, 0, 0, 0, 1.0};
    for (size_t c = 0; c < columns; ++c) {
      const auto n = ParseCsvNumber(rec.fields[c]);
      if (!n || !std::isfinite(*n))
        throw InputError(where + ", column " + std::to_string(c + 1) + " (" + kColumns[c] + "): expected a finite number, got '" +
                         rec.fields[c] + "'");
      v[c] = *n;
    }
    ExternalDirection d;
    d.line = rec.line;
    d.t = v[0];
    const Eigen::Vector3d u(v[1], v[2], v[3]);
    if (!(std::abs(u.norm() - 1.0) <= kUnitTolerance))
      throw InputError(where + ": the direction (" + Number(u.x()) + ", " + Number(u.y()) + ", " + Number(u.z()) +
                       ") has length " + Number(u.norm()) + "; expected a unit vector (length within " + Number(kUnitTolerance) +
                       " of 1) in the array frame");
    d.direction = u.normalized();
    d.weight = v[4];
    if (d.weight < 0)
      throw InputError(where + ", column 5 (weight): expected a weight >= 0, got " + rec.fields[4]);
    if (!out.empty() && d.t < out.back().t)
      throw InputError(where + ": t = " + Number(d.t) + " s comes before the previous row's t = " + Number(out.back().t) +
                       " s (expected rows in time order; rows may share a time)");
    out.push_back(d);
  }
  if (out.empty()) throw InputError(file + ": no directions after the header");
  return out;
}

DirectionLocalization LocalizeDirections(const std::vector<ExternalDirection>& directions, const std::string& source,
                                         const PoseLog& poses, const SearchOptions& options) {
  RayLocalization rays(options.consensus, options.localizer);
  DirectionLocalization result;
  constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();
  for (const ExternalDirection& d : directions) {
    const std::string where = source + ":" + std::to_string(d.line);
    if (!poses.Covers(d.t))
      throw InputError(where + ": t = " + Number(d.t) + " s: the pose log " + poses.source() + " has no pose there (it covers [" +
                       Number(poses.t_first()) + ", " + Number(poses.t_last()) + "] s)");
    Observation o;
    o.t_trigger_s = o.t_window_start_s = o.t_window_end_s = o.t_window_centre_s = d.t;
    OrientObservation(d.direction, poses.At(d.t), &o);
    // What only the Responder measures is not known here: null in the doa event.
    o.residual = o.fit_quality = o.sharpness = kNotMeasured;
    o.quality = d.weight;
    o.usable = d.weight > 0;
    o.weighting = "external";
    o.note = "direction from " + where;  // also keeps two equal directions at one time two events
    const Observation added = rays.Add(std::move(o), d.t, "external", &result.events, &result.localizer_cpu_s);
    result.refused += added.usable && !added.refused.empty() ? 1 : 0;
  }
  return result;
}

}  // namespace skyear
