// Tests for sim/flight (config, plan, render, truth): the paper's flyover as hover points, the pose track, the
// victim's call schedule, config errors that name file and key, and whole flights on the
// built-in synthetic corpus (levels at mic 0, components that sum to the mix, truth.json,
// determinism, nothing written on failure).
#include "sim/flight.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "audio/audio_file.h"
#include "core/error.h"
#include "core/files.h"
#include "datasets/synth_corpus.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

TrajectoryOptions PaperRoute(double h) {
  TrajectoryOptions t;
  t.waypoints_m = {{-500, -4, h}, {-500, 5, h}, {200, 5, h}};
  return t;
}

TEST(PlanFlightTest, PaperFlyoverHasAHoverPointEveryTenMetres) {
  const FlightPlan plan = PlanFlight(PaperRoute(5), 48000);
  ASSERT_EQ(plan.hovers.size(), 72u) << "start, the corner, then x = -490 ... 200";
  EXPECT_NEAR(plan.path_length_m, 709.0, 1e-9);
  EXPECT_EQ(plan.hovers[0].position, Vec3(-500, -4, 5));
  EXPECT_EQ(plan.hovers[1].position, Vec3(-500, 5, 5));
  for (size_t k = 1; k < plan.hovers.size(); ++k) {
    const HoverPoint& h = plan.hovers[k];
    EXPECT_NEAR(h.position.x(), -500.0 + 10.0 * (k - 1), 1e-9) << k;
    EXPECT_EQ(h.position.y(), 5.0);
    EXPECT_EQ(h.position.z(), 5.0);
    EXPECT_EQ(h.begin_sample, plan.hovers[k - 1].end_sample) << "hovers back to back";
    EXPECT_EQ(h.end_sample - h.begin_sample, 96000);
    EXPECT_EQ(plan.trajectory.PositionAt(h.begin_sample + 1234.5), h.position);
  }
  EXPECT_EQ(plan.hovers[36].position, Vec3(-150, 5, 5));
  EXPECT_EQ(plan.hovers[51].position.x(), 0.0) << "a hover point straight past the victim";
  EXPECT_EQ(plan.trajectory.total_samples(), 72 * 96000);
  EXPECT_DOUBLE_EQ(plan.trajectory.duration_s(), 144.0);

  TrajectoryOptions transit = PaperRoute(15);
  transit.transit_speed_mps = 5.0;
  const FlightPlan flown = PlanFlight(transit, 48000);
  ASSERT_EQ(flown.hovers.size(), 72u);
  EXPECT_NEAR(flown.trajectory.duration_s(), 144.0 + 709.0 / 5.0, 1e-3);
  EXPECT_EQ(flown.hovers[2].begin_sample - flown.hovers[1].end_sample, 96000) << "10 m at 5 m/s";
  const double mid_transit = 0.5 * (flown.hovers[2].begin_sample + flown.hovers[1].end_sample);
  EXPECT_NEAR(flown.trajectory.PositionAt(mid_transit).x(), -495.0, 1e-9);
  EXPECT_EQ(flown.trajectory.PositionAt(mid_transit).z(), 15.0);
}

// spacing_m 1e-6 planned billions of hover points (4.5 GB and growing); waypoints 1e7 m apart
// asked for days of audio. Both are refused before anything is planned.
TEST(PlanFlightTest, FlightsBeyondTheWorkBoundsAreRefusedByKey) {
  TrajectoryOptions t = PaperRoute(15);
  t.spacing_m = 1e-6;
  test::ExpectThrowNaming<ConfigError>([&] { t.Validate(); }, {"trajectory.spacing_m", "hover points; expected at most 10000"});
  t = PaperRoute(15);
  t.waypoints_m.back()[0] = 1e7;
  test::ExpectThrowNaming<ConfigError>([&] { t.Validate(); }, {"trajectory.waypoints_m[2]", "within +-100 km"});
  t = PaperRoute(15);
  t.kind = "continuous";
  t.waypoints_m = {{0, 0, 15}, {90e3, 0, 15}};
  t.speed_mps = 5;
  test::ExpectThrowNaming<ConfigError>([&] { t.Validate(); }, {"trajectory", "at most 3600 s"});
  EXPECT_NO_THROW(PaperRoute(15).Validate());
}

TEST(PlanFlightTest, ContinuousFlightAndAlongTrackYaw) {
  TrajectoryOptions t = PaperRoute(5);
  t.kind = "continuous";
  t.speed_mps = 5.0;
  t.yaw = "along-track";
  const FlightPlan plan = PlanFlight(t, 48000);
  EXPECT_TRUE(plan.hovers.empty());
  EXPECT_NEAR(plan.trajectory.duration_s(), 709.0 / 5.0, 1e-4);
  EXPECT_NEAR(plan.trajectory.At(48000).attitude.yaw, M_PI / 2, 1e-12) << "first leg along +y";
  EXPECT_NEAR(plan.trajectory.At(48000 * 100).attitude.yaw, 0.0, 1e-12) << "then along +x";
  EXPECT_NEAR(plan.trajectory.PositionAt(48000 * 1.0).y(), -4.0 + 5.0, 1e-3);
  const Vec3 p = plan.trajectory.PositionAt(48000 * 101.8);  // 1.8 s to the corner, then 100 s at 5 m/s
  EXPECT_NEAR(p.x(), 0.0, 1e-2);
  EXPECT_NEAR(p.y(), 5.0, 1e-12);
}

TEST(PlanFlightTest, PoseTrackCoversTheAudioSortedAndOnTheRoute) {
  const FlightPlan plan = PlanFlight(PaperRoute(5), 48000);
  const auto poses = plan.PoseTrack(50.0);
  ASSERT_EQ(poses.size(), 7201u) << "0 to 144 s every 20 ms";
  EXPECT_EQ(poses.front().t_s, 0.0);
  EXPECT_GE(poses.back().t_s, plan.trajectory.duration_s());
  for (size_t i = 1; i < poses.size(); ++i) ASSERT_GT(poses[i].t_s, poses[i - 1].t_s) << i;
  for (const auto& p : poses) {
    const size_t hover = std::min<size_t>(static_cast<size_t>(p.t_s / 2.0), 71);
    ASSERT_EQ(p.position, plan.hovers[hover].position) << "t = " << p.t_s;
  }
}

TEST(VictimCallsTest, CallsArePausedWithinTheRangeAndReproducible) {
  VictimOptions v;
  v.pause_s = {0.5, 1.5};
  const auto calls = ScheduleVictimCalls(v, 60.0, 48000, 42);
  ASSERT_GE(calls.size(), 17u) << "2 s calls and 0.5-1.5 s pauses in 60 s";
  EXPECT_EQ(calls[0].start_s, 0.0);
  for (size_t i = 0; i < calls.size(); ++i) {
    EXPECT_NEAR(calls[i].end_s - calls[i].start_s, 2.0, 1e-12);
    EXPECT_LT(calls[i].start_s, 60.0);
    if (i > 0) {
      const double pause = calls[i].start_s - calls[i - 1].end_s;
      EXPECT_GE(pause, 0.5 - 1e-4);
      EXPECT_LE(pause, 1.5 + 1e-4);
    }
  }
  const auto again = ScheduleVictimCalls(v, 60.0, 48000, 42);
  ASSERT_EQ(again.size(), calls.size());
  for (size_t i = 0; i < calls.size(); ++i) EXPECT_EQ(again[i].start_s, calls[i].start_s);
  EXPECT_NE(ScheduleVictimCalls(v, 60.0, 48000, 43)[1].start_s, calls[1].start_s);
}

std::string Repo(const std::string& rel) { return (test::SourceDir() / rel).string(); }

TEST(LoadFlightTest, ShippedFlyoversReproduceThePaper) {
  for (const auto& [name, h, alpha] : {std::tuple<std::string, double, double>{"desert", 5.0, 2.0}, {"forest", 15.0, 2.5}}) {
    const LoadedFlight f = LoadFlight(Repo("configs/flights/" + name + ".yaml"));
    EXPECT_EQ(f.scenario.name, name);
    EXPECT_EQ(f.scenario.propagation.alpha, alpha);
    EXPECT_EQ(f.array.num_mics(), 7);
    EXPECT_EQ(f.flight.victim_position(), Vec3::Zero());
    const FlightPlan plan = PlanFlight(f.flight.trajectory, f.array.sample_rate);
    ASSERT_EQ(plan.hovers.size(), 72u);
    EXPECT_EQ(plan.hovers.front().position, Vec3(-500, -4, h));
    EXPECT_EQ(plan.hovers.back().position, Vec3(200, 5, h));
    EXPECT_EQ(f.flight.rotor_positions().size(), 4u);
    EXPECT_NE(f.ResolvedYaml().find("scenario_resolved"), std::string::npos);
  }
}

TEST(LoadFlightTest, ShippedContinuousFlightsCruiseAt5MetresPerSecond) {
  for (const auto& [name, h] : {std::pair<std::string, double>{"desert", 5.0}, {"forest", 15.0}}) {
    const LoadedFlight f = LoadFlight(Repo("configs/flights/" + name + "_continuous.yaml"));
    EXPECT_EQ(f.scenario.name, name);
    EXPECT_EQ(f.flight.victim_position(), Vec3::Zero());
    const FlightPlan plan = PlanFlight(f.flight.trajectory, f.array.sample_rate);
    EXPECT_TRUE(plan.hovers.empty());
    EXPECT_NEAR(plan.path_length_m, 160.0, 1e-9);
    const std::vector<ArrayPose> poses = plan.PoseTrack(50.0);
    ASSERT_GT(poses.size(), 100u);
    EXPECT_EQ(poses.front().position, Vec3(-100, 5, h));
    // 5 m/s: 32 s for 160 m.
    EXPECT_NEAR(poses.back().t_s, 32.0, 0.05);
  }
}

class BadFlightTest : public ::testing::Test {
 protected:
  // A valid flight with `body` appended (YAML keys given later must not repeat earlier ones).
  fs::path Write(const std::string& body, const std::string& name = "flight.yaml", const std::string& scenario = "desert") {
    const fs::path p = dir_ / name;
    WriteTextFileAtomic(p, "base_config: " + Repo("configs/default.yaml") + "\nscenario: " + scenario + "\n" + body);
    return p;
  }
  void ExpectConfigError(const fs::path& file, const std::vector<std::string>& parts) {
    try {
      LoadFlight(file);
      FAIL() << "no error for " << file;
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      for (const auto& part : parts) EXPECT_NE(what.find(part), std::string::npos) << "'" << part << "' not in: " << what;
    }
  }
  test::TempDir dir_;
};

const char* kRoute = "trajectory:\n  waypoints_m: [[0, 0, 5], [20, 0, 5]]\n";

TEST_F(BadFlightTest, ErrorsNameTheFileAndTheKey) {
  EXPECT_NO_THROW(LoadFlight(Write(kRoute)));
  ExpectConfigError(Write("trajectory:\n  kind: zigzag\n  waypoints_m: [[0, 0, 5], [20, 0, 5]]\n"),
                    {"flight.yaml", "trajectory.kind", "hover-points|continuous", "zigzag"});
  ExpectConfigError(Write("trajectory:\n  spacing_m: 0\n  waypoints_m: [[0, 0, 5], [20, 0, 5]]\n"),
                    {"flight.yaml", "trajectory.spacing_m", "positive"});
  ExpectConfigError(Write("trajectory:\n  spacing_m: -3\n  waypoints_m: [[0, 0, 5], [20, 0, 5]]\n"),
                    {"flight.yaml", "trajectory.spacing_m"});
  ExpectConfigError(Write(std::string(kRoute) + "victim:\n  position_m: [1, 2]\n"),
                    {"flight.yaml", "victim.position_m", "3 numbers", "got 2"});
  ExpectConfigError(Write(std::string(kRoute) + "victim:\n  position_m: [a, b, c]\n"),
                    {"flight.yaml:", "victim.position_m", "a list"});
  ExpectConfigError(Write("trajectory:\n  waypoints_m: [[0, 0, 5], [20, 0]]\n"),
                    {"flight.yaml", "trajectory.waypoints_m[1]", "3 numbers"});
  ExpectConfigError(Write("trajectory:\n  waypoints_m: [[0, 0, 5], [20, 0, 5]]\n  spacing: 10\n"),
                    {"flight.yaml", "unknown key trajectory.spacing (line"});
  ExpectConfigError(Write(std::string(kRoute) + "victim:\n  pause_s: [2, 1]\n"), {"flight.yaml", "victim.pause_s"});
  ExpectConfigError(Write(std::string(kRoute) + "render:\n  interpolation:\n    half_width: 5\n"),
                    {"flight.yaml", "render.interpolation.half_width"});
  ExpectConfigError(Write(std::string(kRoute) + "rotors:\n  positions_m: [[0.1, 0, 0]]\n"),
                    {"flight.yaml", "rotors.positions_m[0]", "mic 1"});
  ExpectConfigError(Write("trajectory:\n  waypoints_m: []\n"), {"flight.yaml", "trajectory.waypoints_m"});
  ExpectConfigError(Write("trajectory:\n  hover_seconds: 1.0e-6\n  waypoints_m: [[0, 0, 5], [20, 0, 5]]\n"),
                    {"flight.yaml", "trajectory.hover_seconds", "under one sample"});
}

TEST_F(BadFlightTest, ArrayWithoutMicsNamesBothFiles) {
  WriteTextFileAtomic(dir_ / "empty_array.yaml", "name: nothing\nmics: []\n");
  ExpectConfigError(Write(std::string(kRoute) + "array: empty_array.yaml\n"),
                    {"flight.yaml", "array", "empty_array.yaml", "array.mics", "at least 2"});
  ExpectConfigError(Write(std::string(kRoute) + "array: missing.yaml\n"), {"flight.yaml", "array", "missing.yaml"});
  ExpectConfigError(Write(kRoute, "moon.yaml", "moon"), {"moon.yaml", "scenario", "moon"});
  WriteTextFileAtomic(dir_ / "base.yaml", std::string("base_config: nowhere.yaml\n") + kRoute);
  ExpectConfigError(dir_ / "base.yaml", {"base.yaml", "base_config", "nowhere.yaml"});
}

// Whole flights on the synthetic corpus: short route, 1 s hovers.
class SimulateFlightTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    corpus_dir_ = new test::TempDir();
    SynthCorpusOptions o;
    o.seconds_per_class = 8;
    WriteSyntheticCorpus(corpus_dir_->path(), o);
  }
  static void TearDownTestSuite() {
    delete corpus_dir_;
    corpus_dir_ = nullptr;
  }
  LoadedFlight Flight(const std::string& extra = "") {
    const fs::path p = dir_ / "short.yaml";
    WriteTextFileAtomic(p, "base_config: " + Repo("configs/default.yaml") + "\nscenario: " +
                               Repo("configs/scenarios/desert.yaml") +
                               "\nseed: 5\nvictim:\n  position_m: [0, 0, 0]\n  pause_s: [0.2, 0.4]\n"
                               "trajectory:\n  waypoints_m: [[-10, 5, 5], [10, 5, 5]]\n  hover_seconds: 1\n" +
                               extra);
    return LoadFlight(p);
  }
  Corpus SynthCorpus() const { return LoadManifest(corpus_dir_->path() / "manifest.csv"); }
  FlightRequest Request(const std::string& name, bool components = false) const {
    FlightRequest r;
    r.out_dir = dir_ / name;
    r.write_components = components;
    r.threads = 2;
    return r;
  }
  static test::TempDir* corpus_dir_;
  test::TempDir dir_;
};
test::TempDir* SimulateFlightTest::corpus_dir_ = nullptr;

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(ReadTextFile(p)); }

TEST_F(SimulateFlightTest, WritesAudioPosesAndTruthThatAgree) {
  const LoadedFlight flight = Flight();
  const FlightSummary s = SimulateFlight(flight, SynthCorpus(), Request("out", true));
  const fs::path out = dir_ / "out";
  EXPECT_EQ(s.seed, 5u);
  EXPECT_EQ(s.hover_points, 3);
  const AudioBuffer mix = ReadAudio(out / "array.wav");
  const AudioBuffer victim = ReadAudio(out / "victim.wav"), noise = ReadAudio(out / "noise.wav");
  EXPECT_EQ(mix.channels, 7);
  EXPECT_EQ(mix.sample_rate, 48000);
  EXPECT_EQ(mix.frames(), 3 * 48000);
  ASSERT_EQ(victim.samples.size(), mix.samples.size());
  double worst = 0.0;
  for (size_t i = 0; i < mix.samples.size(); ++i)
    worst = std::max(worst, std::fabs(static_cast<double>(mix.samples[i]) - victim.samples[i] - noise.samples[i]));
  EXPECT_LT(worst, 1e-6) << "array.wav = victim.wav + noise.wav";

  const auto truth = ReadJson(out / "truth.json");
  EXPECT_EQ(truth["seed"], 5);
  EXPECT_EQ(truth["audio"]["frames"], 3 * 48000);
  EXPECT_EQ(truth["propagation"]["law"], "intensity");
  EXPECT_EQ(truth["propagation"]["alpha"], 2.0);
  EXPECT_EQ(truth["scenario"]["name"], "desert");
  EXPECT_EQ(truth["corpus"]["recordings"]["victim"], 4);
  const auto& measured = truth["levels_db_spl"]["measured_mic0"];
  EXPECT_NEAR(measured["uav_active"].get<double>(), 75.0, 1.0);
  EXPECT_NEAR(measured["ambience_active"].get<double>(), 25.0, 1.0);
  EXPECT_NEAR(s.uav_db_spl_mic0, 75.0, 1.0);
  const auto& obs = truth["observations"];
  ASSERT_EQ(obs.size(), 3u);
  EXPECT_NEAR(obs[1]["distance_m"].get<double>(), std::sqrt(50.0), 1e-9);
  EXPECT_EQ(obs[1]["uav_position_m"], nlohmann::json::parse("[0.0, 5.0, 5.0]"));
  EXPECT_EQ(obs[2]["start_s"], 2.0);
  const auto& calls = truth["victim"]["calls"];
  ASSERT_GE(calls.size(), 1u);
  for (const auto& c : calls) {
    EXPECT_NEAR(c["emission_end_s"].get<double>() - c["emission_start_s"].get<double>(), 2.0, 1e-9);
    EXPECT_EQ(c["files"].size(), 2u);
    if (!c["heard"].get<bool>()) continue;
    // The first call is heard at mic 0 after the flight time from the victim, ~12.2 m.
    EXPECT_GT(c["arrival_start_s"].get<double>(), c["emission_start_s"].get<double>());
    EXPECT_LT(c["arrival_start_s"].get<double>() - c["emission_start_s"].get<double>(), 13.0 / 343.0);
  }
  EXPECT_NEAR(calls[0]["arrival_start_s"].get<double>(), (Vec3(-10, 5, 5.02).norm()) / 343.0, 2.0 / 48000);

  // poses.csv: the header, 50 Hz rows from 0 past the end, on the hover points.
  std::ifstream poses(out / "poses.csv");
  std::string line;
  std::getline(poses, line);
  EXPECT_EQ(line, "t,x,y,z,roll,pitch,yaw");
  int rows = 0;
  double last_t = -1;
  while (std::getline(poses, line)) {
    double t, x, y, z;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &t, &x, &y, &z), 4) << line;
    EXPECT_GT(t, last_t);
    last_t = t;
    const int hover = std::min(2, static_cast<int>(t));
    EXPECT_NEAR(x, -10.0 + 10.0 * hover, 1e-9) << line;
    EXPECT_EQ(y, 5.0);
    ++rows;
  }
  EXPECT_EQ(rows, 151);
  EXPECT_GE(last_t, 3.0);
  EXPECT_TRUE(fs::exists(out / "resolved_config.yaml"));
}

TEST_F(SimulateFlightTest, SameSeedSameFilesOtherSeedOtherAudio) {
  const LoadedFlight flight = Flight();
  SimulateFlight(flight, SynthCorpus(), Request("a"));
  FlightRequest single_thread = Request("b");
  single_thread.threads = 1;  // the thread count does not change a sample
  SimulateFlight(flight, SynthCorpus(), single_thread);
  for (const char* f : {"poses.csv", "truth.json", "resolved_config.yaml"})
    EXPECT_EQ(ReadTextFile(dir_ / "a" / f), ReadTextFile(dir_ / "b" / f)) << f;
  // Sample for sample: libsndfile stamps the float WAV's PEAK chunk with the wall-clock second.
  const AudioBuffer a = ReadAudio(dir_ / "a" / "array.wav"), b = ReadAudio(dir_ / "b" / "array.wav");
  EXPECT_EQ(a.channels, b.channels);
  EXPECT_TRUE(a.samples == b.samples) << "array.wav differs between runs with the same seed";
  FlightRequest other = Request("c");
  other.seed = 6;
  SimulateFlight(flight, SynthCorpus(), other);
  EXPECT_FALSE(a.samples == ReadAudio(dir_ / "c" / "array.wav").samples);
  EXPECT_EQ(ReadJson(dir_ / "c" / "truth.json")["seed"], 6);
  EXPECT_FALSE(fs::exists(dir_ / "a" / "victim.wav")) << "components only when asked";
}

TEST_F(SimulateFlightTest, NothingIsWrittenWhenTheCorpusLacksVictims) {
  Corpus corpus = SynthCorpus();
  std::vector<CorpusEntry> kept;
  for (const auto& e : corpus.entries)
    if (e.role != Role::kVictim) kept.push_back(e);
  corpus.entries = kept;
  EXPECT_THROW(SimulateFlight(Flight(), corpus, Request("none")), InputError);
  EXPECT_FALSE(fs::exists(dir_ / "none"));
}

}  // namespace
}  // namespace skyear
