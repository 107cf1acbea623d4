// Tests for evaluation/direction_localization (skyear localize): directions in the array
// frame towards a known source, seen from known poses along a yawed route, give the source
// within 0.2 m through the toolkit's localiser, and each ray is the pose's rotation of its
// direction (as the Responder's); a sky-side direction is refused with the reason and a
// weight-0 one reported but not used; a malformed CSV (header, field, number, length of the
// direction, order, time outside the pose log) is refused naming the file, the line and the
// field; through the program, the events end in a localize summary with the fix, and a bad line
// exits 1 naming it.
#include "evaluation/direction_localization.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"
#include "runtime/doa.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

using test::ExpectThrowNaming;

const double kYaw = 0.5;  // rad: the array frame is not the world frame
const Eigen::Vector3d kSource(3.0, -2.0, 0.0);

// Level flight at 5 m/s along y = 5, h = 5, x = -40..40 m (16 s), yaw kYaw, 50 Hz.
std::string PoseCsv() {
  std::ostringstream s;
  s << "t,x,y,z,roll,pitch,yaw\n";
  for (int i = 0; i <= 800; ++i) {
    const double t = i * 0.02;
    s << t << "," << (-40.0 + 5.0 * t) << ",5,5,0,0," << kYaw << "\n";
  }
  return s.str();
}

Eigen::Vector3d PositionAt(double t) { return {-40.0 + 5.0 * t, 5.0, 5.0}; }

// The direction towards the source in the array frame at t, turned by a Gaussian error.
Eigen::Vector3d BodyDirection(double t, double sigma_deg, Rng& rng) {
  const Eigen::Matrix3d r = BodyToWorld(0, 0, kYaw);
  Eigen::Vector3d d = r.transpose() * (kSource - PositionAt(t)).normalized();
  const Eigen::Vector3d e1 = d.unitOrthogonal(), e2 = d.cross(e1);
  return (d + sigma_deg * M_PI / 180.0 * (rng.Normal() * e1 + rng.Normal() * e2)).normalized();
}

void Write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

SearchOptions Defaults() {
  SearchOptions o;
  o.Validate();
  return o;
}

TEST(DirectionLocalization, RaysFromKnownPosesGiveTheSource) {
  test::TempDir dir;
  Write(dir / "poses.csv", PoseCsv());
  Rng rng(7);
  std::ostringstream csv;
  csv.precision(6);
  csv << std::fixed << "t,x,y,z,weight\n";
  for (double t = 0.25; t < 16.0; t += 0.5) {
    const Eigen::Vector3d d = BodyDirection(t, 1.0, rng);
    csv << t << "," << d.x() << "," << d.y() << "," << d.z() << ",0.8\n";
  }
  // A sky-side direction (refused with the reason) and a weight-0 one (reported, unused).
  csv << "16.0,0,0,1,1\n16.0,0,0,-1,0\n";
  Write(dir / "directions.csv", csv.str());

  const auto directions = ReadDirections(dir / "directions.csv");
  ASSERT_EQ(directions.size(), 34u);
  EXPECT_EQ(directions.front().line, 2);
  const PoseLog poses = PoseLog::Load(dir / "poses.csv");
  const DirectionLocalization r = LocalizeDirections(directions, "directions.csv", poses, Defaults());

  int doas = 0, refused = 0, unusable = 0;
  const SearchEvent* last_fix = nullptr;
  for (const SearchEvent& e : r.events) {
    if (e.type == SearchEvent::Type::kDoa) {
      const Observation& o = e.observation;
      ++doas;
      // The ray is the pose's rotation of the direction, from the pose's position.
      const Pose p = poses.At(o.t_window_centre_s);
      EXPECT_LT((o.origin - p.position).norm(), 1e-9);
      EXPECT_LT((o.world_direction - p.BodyToWorld() * o.body_direction).norm(), 1e-9);
      EXPECT_NE(o.note.find("directions.csv:"), std::string::npos);
      if (!o.refused.empty()) {
        ++refused;
        EXPECT_NE(o.refused.find("sky-side"), std::string::npos) << o.refused;
      }
      unusable += o.usable ? 0 : 1;
      // The doa event says what is not measured here: null, not a made-up number.
      const auto j = nlohmann::json::parse(SearchEventJson(e));
      EXPECT_TRUE(j["fit_quality"].is_null());
      EXPECT_EQ(j["weighting"], "external");
    }
    if (e.type == SearchEvent::Type::kPosition) last_fix = &e;
  }
  EXPECT_EQ(doas, 34);
  EXPECT_EQ(refused, 1);
  EXPECT_EQ(r.refused, 1);
  EXPECT_EQ(unusable, 1);
  ASSERT_NE(last_fix, nullptr);
  EXPECT_LT((last_fix->position.position - kSource).norm(), 0.2) << last_fix->position.position.transpose();
  EXPECT_GE(last_fix->evidence.support, 20);
}

TEST(DirectionLocalization, MalformedCsvIsRefusedNamingTheLine) {
  test::TempDir dir;
  auto refused = [&](const std::string& text, const std::vector<std::string>& names) {
    Write(dir / "d.csv", text);
    ExpectThrowNaming<InputError>([&] { ReadDirections(dir / "d.csv"); }, names);
  };
  refused("t,x,y\n0,1,0\n", {"d.csv:1", "header 't,x,y'", "t,x,y,z"});
  refused("t,x,y,z\n0,1,0,0\n0.5,0,abc,1\n", {"d.csv:3", "column 3 (y)", "finite number", "'abc'"});
  refused("t,x,y,z,weight\n0,1,0,0,1\n0.5,0,1,0\n", {"d.csv:3", "4 field(s), expected 5"});
  refused("t,x,y,z\n0,0.5,0,0\n", {"d.csv:2", "length 0.5", "unit vector"});
  refused("t,x,y,z,weight\n0,1,0,0,-1\n", {"d.csv:2", "column 5 (weight)", ">= 0"});
  refused("t,x,y,z\n1,1,0,0\n0.5,1,0,0\n", {"d.csv:3", "comes before"});
  refused("t,x,y,z\n0,nan,0,0\n", {"d.csv:2", "column 2 (x)"});
  refused("t,x,y,z\n", {"d.csv", "no directions"});

  Write(dir / "poses.csv", PoseCsv());
  Write(dir / "late.csv", "t,x,y,z\n1,0,0,-1\n20,0,0,-1\n");
  const PoseLog poses = PoseLog::Load(dir / "poses.csv");
  ExpectThrowNaming<InputError>([&] { LocalizeDirections(ReadDirections(dir / "late.csv"), "late.csv", poses, Defaults()); },
                                {"late.csv:3", "t = 20 s", "no pose", "[0, 16]"});
}

TEST(DirectionLocalization, ProgramWritesRunEventsAndRefusesBadLines) {
  test::TempDir dir;
  Write(dir / "poses.csv", PoseCsv());
  Rng rng(3);
  std::ostringstream csv;
  csv.precision(6);
  csv << std::fixed << "t,x,y,z\n";
  for (double t = 0.25; t < 16.0; t += 0.5) {
    const Eigen::Vector3d d = BodyDirection(t, 0.5, rng);
    csv << t << "," << d.x() << "," << d.y() << "," << d.z() << "\n";
  }
  Write(dir / "directions.csv", csv.str());
  const std::string bin = test::SkyearBinary().string();
  const auto ok = test::RunCommand(bin + " --log-level warn localize --directions " + (dir / "directions.csv").string() +
                                   " --poses " + (dir / "poses.csv").string() + " --out " + (dir / "events.jsonl").string() +
                                   " --config " + (test::SourceDir() / "configs/default.yaml").string() +
                                   " --set search.consensus.min_rays=5");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  std::ifstream in(dir / "events.jsonl");
  std::string line, last;
  int doas = 0;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    doas += j["type"] == "doa";
    last = line;
  }
  EXPECT_EQ(doas, 32);
  const auto summary = nlohmann::json::parse(last);
  EXPECT_EQ(summary["type"], "summary");
  EXPECT_EQ(summary["command"], "localize");
  ASSERT_TRUE(summary.contains("final_position"));
  const Eigen::Vector3d p(summary["final_position"]["x"], summary["final_position"]["y"], summary["final_position"]["z"]);
  EXPECT_LT((p - kSource).norm(), 0.2);
  EXPECT_NE(summary["options"].get<std::string>().find("min_rays: 5"), std::string::npos) << summary["options"];

  Write(dir / "bad.csv", "t,x,y,z\n0.25,0,0,-1\n0.75,0,0,-1,1\n");
  const auto bad = test::RunCommand(bin + " localize --directions " + (dir / "bad.csv").string() + " --poses " +
                                    (dir / "poses.csv").string() + " --out " + (dir / "bad.jsonl").string());
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("bad.csv:3"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.jsonl"));
}

}  // namespace
}  // namespace skyear
