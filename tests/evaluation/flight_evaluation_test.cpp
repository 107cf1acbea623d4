// Tests for evaluation/flight_evaluation through `skyear evaluate-flight`: on events of
// `skyear run` over a short simulated flight, observations.csv has a row per truth
// observation, summary.json the promised keys with DoA errors recomputed from the events,
// and events of a known ray geometry give the expected DoA and localisation errors (exactly
// 0, 90 and 180 degrees for a ray at the victim, perpendicular to it and reversed); a
// malformed events file fails naming file and line, writing nothing.
#include "evaluation/flight_evaluation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

class FlightEvaluationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    flight_ = new test::TinyFlight(test::MakeTinyFlight(dir_->path()));
  }
  static void TearDownTestSuite() {
    delete flight_;
    delete dir_;
  }
  static fs::path Truth() { return flight_->flight_dir / "truth.json"; }
  static test::TempDir* dir_;
  static test::TinyFlight* flight_;
};
test::TempDir* FlightEvaluationTest::dir_ = nullptr;
test::TinyFlight* FlightEvaluationTest::flight_ = nullptr;

TEST_F(FlightEvaluationTest, RunThenEvaluateGivesARowPerObservationAndTheSummary) {
  const fs::path events = dir_->path() / "events.jsonl", out = dir_->path() / "eval";
  const std::string cfg = (test::SourceDir() / "configs" / "default.yaml").string();
  auto r = test::RunCommand(test::SkyearBinary().string() + " --threads 1 --log-level warn run --model " +
                            flight_->model.string() + " --array " + flight_->array_config.string() + " --input " +
                            (flight_->flight_dir / "array.wav").string() + " --poses " +
                            (flight_->flight_dir / "poses.csv").string() + " --config " + cfg +
                            " --set search.sentinel.threshold=1e-9 --out " + events.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunCommand(test::SkyearBinary().string() + " evaluate-flight --events " + events.string() + " --truth " +
                       Truth().string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("final localisation error"), std::string::npos) << r.output;

  const json truth = json::parse(ReadTextFile(Truth()));
  const json s = json::parse(ReadTextFile(out / "summary.json"));
  for (const char* key : {"final_error_m", "median_doa_error_deg", "observations", "triggers", "doas", "positions",
                          "true_triggers", "false_triggers", "propagation", "seed", "cpu_s_per_flight_s"})
    EXPECT_TRUE(s.contains(key)) << key;
  EXPECT_EQ(s["observations"], truth["observations"].size());
  EXPECT_EQ(s["seed"], 5);
  EXPECT_GE(s["triggers"].get<int>(), 2);
  // Every window is anomalous at this threshold, and each gets a DoA, the first too (its
  // clip ends at 0.96 s, after the default 0.5 s Responder window has been recorded).
  EXPECT_EQ(s["doas"].get<int>(), s["windows"].get<int>());
  // The median DoA error recomputed here from the events and the truth: the angle between
  // each doa event's world_direction and the direction from its origin to the victim.
  const std::vector<double> v = truth["victim"]["position_m"].get<std::vector<double>>();
  std::vector<double> errors;
  std::istringstream lines(ReadTextFile(events));
  for (std::string line; std::getline(lines, line);) {
    const json e = json::parse(line);
    if (e["type"] != "doa") continue;
    const auto o = e["origin"].get<std::vector<double>>(), d = e["world_direction"].get<std::vector<double>>();
    double dot = 0, nd = 0, nt = 0;
    for (int i = 0; i < 3; ++i) dot += d[i] * (v[i] - o[i]), nd += d[i] * d[i], nt += (v[i] - o[i]) * (v[i] - o[i]);
    errors.push_back(std::acos(std::clamp(dot / std::sqrt(nd * nt), -1.0, 1.0)) * 180 / M_PI);
  }
  ASSERT_EQ(static_cast<int>(errors.size()), s["doas"].get<int>());
  std::sort(errors.begin(), errors.end());
  const size_t n = errors.size();
  const double median = n % 2 ? errors[n / 2] : 0.5 * (errors[n / 2 - 1] + errors[n / 2]);
  EXPECT_NEAR(s["median_doa_error_deg"].get<double>(), median, 1e-5);

  const std::string csv = ReadTextFile(out / "observations.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "observation,start_s,end_s,uav_x,uav_y,uav_z,distance_m,snr_db,max_d_re,triggered,doas,doa_error_deg,"
            "position_error_m");
  EXPECT_EQ(static_cast<size_t>(std::count(csv.begin(), csv.end(), '\n')), 1 + truth["observations"].size());
}

// Hand-written events: two rays at known angles from the truth, and a position 3-4-0 m off.
TEST_F(FlightEvaluationTest, ErrorsOfKnownRaysAndPosition) {
  const json truth = json::parse(ReadTextFile(Truth()));
  const json& o = truth["observations"][0];
  const double t0 = o["start_s"], t1 = o["end_s"];
  const std::vector<double> p = o["uav_position_m"].get<std::vector<double>>();
  const std::vector<double> v = truth["victim"]["position_m"].get<std::vector<double>>();
  // The true direction, and the same turned by 10 degrees about the vertical axis.
  const double dx = v[0] - p[0], dy = v[1] - p[1], dz = v[2] - p[2], n = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double a = 10 * M_PI / 180;
  const std::vector<double> exact = {dx / n, dy / n, dz / n};
  const std::vector<double> turned = {(dx * std::cos(a) - dy * std::sin(a)) / n, (dx * std::sin(a) + dy * std::cos(a)) / n, dz / n};
  const double horizontal = std::sqrt(dx * dx + dy * dy) / n;
  const double expected_turned = std::acos(std::cos(a) * horizontal * horizontal + (dz / n) * (dz / n)) * 180 / M_PI;
  std::ostringstream ev;
  const double mid = 0.5 * (t0 + t1);
  ev << json{{"type", "window"}, {"t", mid}, {"clip_start_s", mid - 0.48}, {"clip_end_s", mid + 0.48}, {"d_re", 2.0}}.dump() << "\n";
  for (const auto& dir : {exact, turned})
    ev << json{{"type", "doa"}, {"t", mid}, {"t_trig", mid}, {"window_start_s", mid - 0.25}, {"window_end_s", mid + 0.25},
               {"origin", p}, {"world_direction", dir}, {"quality", 1.0}, {"usable", true}}
              .dump()
       << "\n";
  ev << json{{"type", "position"}, {"t", mid}, {"x", v[0] + 3}, {"y", v[1] + 4}, {"z", v[2]}, {"rays_used", 2}}.dump() << "\n";
  const fs::path events = dir_->path() / "known.jsonl", out = dir_->path() / "known_eval";
  WriteTextFileAtomic(events, ev.str());
  EvaluateFlight(events, Truth(), out);
  const json s = json::parse(ReadTextFile(out / "summary.json"));
  EXPECT_NEAR(s["final_error_m"].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(s["median_doa_error_deg"].get<double>(), expected_turned / 2, 1e-6);  // median of 0 and the turned ray
}

// One doa event from `origin` along `direction`, evaluated alone: the summary's median DoA
// error is that ray's error.
double DoaErrorOfOneRay(const fs::path& dir, const fs::path& truth, const std::vector<double>& origin,
                        const std::vector<double>& direction) {
  static int n = 0;
  const fs::path events = dir / ("ray" + std::to_string(n) + ".jsonl"), out = dir / ("ray" + std::to_string(n) + "_eval");
  ++n;
  std::ostringstream ev;
  ev << json{{"type", "window"}, {"t", 1.0}, {"clip_start_s", 0.04}, {"clip_end_s", 1.0}, {"d_re", 2.0}}.dump() << "\n"
     << json{{"type", "doa"}, {"t", 1.0}, {"t_trig", 1.0}, {"window_start_s", 0.0}, {"window_end_s", 1.0},
             {"origin", origin}, {"world_direction", direction}, {"quality", 1.0}, {"usable", true}}
            .dump()
     << "\n";
  WriteTextFileAtomic(events, ev.str());
  EvaluateFlight(events, truth, out);
  const json s = json::parse(ReadTextFile(out / "summary.json"));
  EXPECT_EQ(s["doas"], 1);
  return s["median_doa_error_deg"].get<double>();
}

TEST_F(FlightEvaluationTest, RayAtTheVictimIsZeroReversedIs180PerpendicularIs90) {
  const json truth = json::parse(ReadTextFile(Truth()));
  const std::vector<double> v = truth["victim"]["position_m"].get<std::vector<double>>();
  // From 10 m straight above the victim (not a UAV position of the truth: the error must be
  // measured from the event's own origin): down, up and level are exact in floating point.
  const std::vector<double> above = {v[0], v[1], v[2] + 10};
  EXPECT_NEAR(DoaErrorOfOneRay(dir_->path(), Truth(), above, {0, 0, -1}), 0.0, 1e-9);
  EXPECT_NEAR(DoaErrorOfOneRay(dir_->path(), Truth(), above, {0, 0, 1}), 180.0, 1e-9);
  EXPECT_NEAR(DoaErrorOfOneRay(dir_->path(), Truth(), above, {1, 0, 0}), 90.0, 1e-9);
  EXPECT_NEAR(DoaErrorOfOneRay(dir_->path(), Truth(), above, {0, -2, 0}), 90.0, 1e-9);
  EXPECT_NEAR(DoaErrorOfOneRay(dir_->path(), Truth(), above, {2, 0, -2}), 45.0, 1e-9) << "a direction of length 2.8";
  // From a 3-4-12 m offset, oblique: the direction to the victim is (-3, -4, -12) / 13, its
  // reverse, and (4, -3, 0) is perpendicular to both. acos near +-1 turns one rounding of
  // the dot product into ~1e-6 degrees, hence the looser tolerance there.
  const std::vector<double> oblique = {v[0] + 3, v[1] + 4, v[2] + 12};
  EXPECT_NEAR(DoaErrorOfOneRay(dir_->path(), Truth(), oblique, {-3, -4, -12}), 0.0, 1e-5);
  EXPECT_NEAR(DoaErrorOfOneRay(dir_->path(), Truth(), oblique, {0.3, 0.4, 1.2}), 180.0, 1e-5);
  EXPECT_NEAR(DoaErrorOfOneRay(dir_->path(), Truth(), oblique, {4, -3, 0}), 90.0, 1e-9);
}

TEST_F(FlightEvaluationTest, MalformedEventsNameFileAndLineAndWriteNothing) {
  const fs::path events = dir_->path() / "bad.jsonl", out = dir_->path() / "bad_eval";
  WriteTextFileAtomic(events, "{\"type\":\"window\",\"clip_start_s\":0,\"clip_end_s\":0.96,\"d_re\":1}\n{\"type\":\"doa\"}\n");
  try {
    EvaluateFlight(events, Truth(), out);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.jsonl:2"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
}

// Each of these gave exit 0: doubled counts, a NaN direction counted as a usable 90 degree
// ray, scores against another flight's truth.
TEST_F(FlightEvaluationTest, EventsThatDoNotBelongToTheTruthAreRefused) {
  const json truth = json::parse(ReadTextFile(Truth()));
  const double seconds = truth["audio"]["duration_s"];
  const std::string window = json{{"type", "window"}, {"t", 1.0}, {"clip_start_s", 0.04}, {"clip_end_s", 1.0}, {"d_re", 2.0}}.dump();
  const std::string doa = json{{"type", "doa"}, {"t", 1.0}, {"t_trig", 1.0}, {"window_start_s", 0.0}, {"window_end_s", 1.0},
                               {"origin", {0, 0, 10}}, {"world_direction", {0, 0, -1}}, {"quality", 1.0}, {"usable", true}}.dump();
  auto error_of = [&](const std::string& name, const std::string& text) {
    const fs::path events = dir_->path() / (name + ".jsonl"), out = dir_->path() / (name + "_eval");
    WriteTextFileAtomic(events, text);
    try {
      EvaluateFlight(events, Truth(), out);
    } catch (const InputError& e) {
      EXPECT_FALSE(fs::exists(out)) << name << ": nothing written";
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string e = error_of("twice", window + "\n" + doa + "\n" + window + "\n" + doa + "\n");
  EXPECT_NE(e.find("twice.jsonl:3: repeats the window event of line 1"), std::string::npos) << e;
  std::string zero = doa;
  zero.replace(zero.find("[0,0,-1]"), 8, "[0,0,0]");
  e = error_of("zero", window + "\n" + zero + "\n");
  EXPECT_NE(e.find("zero.jsonl:2: key 'world_direction': expected a non-zero finite direction"), std::string::npos) << e;
  const std::string late = json{{"type", "window"}, {"t", seconds + 5}, {"clip_start_s", seconds + 4}, {"clip_end_s", seconds + 5},
                                {"d_re", 2.0}}.dump();
  e = error_of("late", window + "\n" + late + "\n");
  EXPECT_NE(e.find("do not belong together: a window ends at"), std::string::npos) << e;
  const std::string summary = json{{"type", "summary"}, {"audio_seconds", seconds * 2}, {"input", "array.wav"}}.dump();
  e = error_of("longer", window + "\n" + summary + "\n");
  EXPECT_NE(e.find("do not belong together: the run read"), std::string::npos) << e;
}

}  // namespace
}  // namespace skyear
