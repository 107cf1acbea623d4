// Tests for runtime/search_pipeline and the `skyear run` command on a short simulated flight
// with a tiny exported model: streaming equals offline (random-size chunks give the same
// events as one chunk), every anomalous window (or, if asked, every trigger) gets a DoA,
// cleared windows feed the Responder's noise estimate, rays give a position, and bad input
// (a pose log shorter than the audio, unsorted or NaN poses, a channel count other than the
// array's) fails naming the culprit, with no events file written. A streamed pose log that
// stops gives no_pose events, never a ray; NaN samples are replaced by 0 and counted.
#include "runtime/search_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "audio/audio_file.h"
#include "core/files.h"
#include "core/options.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

class SearchPipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    flight_ = new test::TinyFlight(test::MakeTinyFlight(dir_->path()));
    model_ = new ExportedModel(ExportedModel::Load(flight_->model));
  }
  static void TearDownTestSuite() {
    delete model_;
    delete flight_;
    delete dir_;
  }

  // Every window triggers (subject to the refractory period), so the Responder and the
  // localiser run whatever the tiny model scores.
  static SearchOptions AlwaysTrigger() {
    SearchOptions o;
    o.sentinel.threshold = 1e-9;
    return o;
  }

  // All events of the flight's array.wav fed in chunks (chunk_seed 0: one chunk), as JSON lines.
  static std::vector<std::string> Events(const SearchOptions& options, uint64_t chunk_seed) {
    return Events(options, chunk_seed, PoseLog::Load(flight_->flight_dir / "poses.csv"),
                  ReadAudio(flight_->flight_dir / "array.wav"));
  }
  static std::vector<std::string> Events(const SearchOptions& options, uint64_t chunk_seed, const PoseLog& poses,
                                         const AudioBuffer& audio) {
    const ArrayConfig array = LoadOptionsFile<ArrayConfig>(flight_->array_config);
    SearchPipeline pipeline(*model_, array, poses, options);
    std::vector<std::string> lines;
    auto drain = [&] {
      for (const auto& e : pipeline.TakeEvents()) lines.push_back(SearchEventJson(e));
    };
    Rng rng(chunk_seed);
    const int64_t frames = audio.frames();
    for (int64_t i = 0; i < frames;) {
      const int64_t n = chunk_seed == 0 ? frames : std::min<int64_t>(frames - i, 1 + static_cast<int64_t>(rng.Below(30000)));
      pipeline.AcceptWaveform(audio.samples.data() + i * audio.channels, n);
      if (rng.Below(2)) drain();
      i += n;
    }
    pipeline.InputFinished();
    drain();
    last_non_finite_ = pipeline.non_finite_samples();
    last_no_pose_ = pipeline.no_pose_windows();
    return lines;
  }
  static int64_t last_non_finite_;
  static int last_no_pose_;

  static std::string Run(const std::string& args) {
    return test::SkyearBinary().string() + " --threads 1 --log-level warn run --model " + flight_->model.string() + " " + args;
  }

  static test::TempDir* dir_;
  static test::TinyFlight* flight_;
  static ExportedModel* model_;
};
test::TempDir* SearchPipelineTest::dir_ = nullptr;
test::TinyFlight* SearchPipelineTest::flight_ = nullptr;
ExportedModel* SearchPipelineTest::model_ = nullptr;
int64_t SearchPipelineTest::last_non_finite_ = 0;
int SearchPipelineTest::last_no_pose_ = 0;

// Events compared as sets: where a DoA falls among the window events depends on when its
// window arrived.
std::vector<std::string> Sorted(std::vector<std::string> v) {
  std::sort(v.begin(), v.end());
  return v;
}

int Count(const std::vector<std::string>& lines, const std::string& type) {
  int n = 0;
  for (const auto& l : lines) n += l.find("\"type\":\"" + type + "\"") != std::string::npos ? 1 : 0;
  return n;
}

// Events of `type` whose window ends late enough for a whole Responder window before it
// (the first clip ends at 0.96 s, before the default 1 s window could begin).
int Observable(const std::vector<std::string>& lines, const std::string& type, const SearchOptions& o) {
  int n = 0;
  for (const auto& l : lines) {
    const auto j = nlohmann::json::parse(l);
    if (j["type"] != type) continue;
    const double end = type == "trigger" ? j["t_trig"].get<double>() : j["clip_end_s"].get<double>();
    n += end >= o.responder.retro_seconds - 1e-9 ? 1 : 0;
  }
  return n;
}

TEST_F(SearchPipelineTest, RandomChunksGiveTheEventsOfOneChunk) {
  const SearchOptions options = AlwaysTrigger();
  const auto offline = Events(options, 0);
  // 6 s of flight, a hop every 0.5 s; triggers at most every 2 s (refractory); every
  // anomalous window a DoA, the triggering ones marked so.
  EXPECT_GE(Count(offline, "window"), 9);
  EXPECT_GE(Count(offline, "trigger"), 2);
  EXPECT_EQ(Count(offline, "doa"), Observable(offline, "window", options));
  int from_trigger = 0;
  for (const auto& l : offline) from_trigger += l.find("\"from\":\"trigger\"") != std::string::npos ? 1 : 0;
  EXPECT_EQ(from_trigger, Observable(offline, "trigger", options));
  // The same events with the same values; where a DoA falls among the window events depends
  // on when the post window arrived, so they are compared as sets.
  for (uint64_t seed : {1, 2, 3}) EXPECT_EQ(Sorted(Events(AlwaysTrigger(), seed)), Sorted(offline)) << "chunk seed " << seed;
}

// A streamed log whose rows stop at 3 s (a flight controller that went quiet): every window
// the Responder would observe after that is a no_pose event, and no DoA or ray uses a pose
// the log does not have.
TEST_F(SearchPipelineTest, PosesThatStopGiveNoPoseEventsNeverARay) {
  const PoseLog file = PoseLog::Load(flight_->flight_dir / "poses.csv");
  PoseLog streamed = PoseLog::Streamed("stream");
  for (const Pose& p : file.poses())
    if (p.t <= 3.0) streamed.Append(p, "row");
  const auto lines = Events(AlwaysTrigger(), 2, streamed, ReadAudio(flight_->flight_dir / "array.wav"));
  const int no_pose = Count(lines, "no_pose");
  EXPECT_GE(no_pose, 3);
  EXPECT_EQ(no_pose, last_no_pose_);
  int doas = 0;
  for (const auto& l : lines) {
    const auto j = nlohmann::json::parse(l);
    if (j["type"] == "doa") {
      ++doas;
      EXPECT_LE(0.5 * (j["window_start_s"].get<double>() + j["window_end_s"].get<double>()), 3.0 + streamed.hold_seconds() + 1e-6);
    }
    if (j["type"] == "no_pose") {
      EXPECT_GT(j["window_centre_s"].get<double>(), 3.0);
      EXPECT_NEAR(j["poses_end_s"].get<double>(), streamed.t_last(), 1e-12);
    }
  }
  EXPECT_GE(doas, 2);
  // The windows before the stop are observed as with the whole log.
  EXPECT_EQ(doas + no_pose, Count(Events(AlwaysTrigger(), 2), "doa"));
}

TEST_F(SearchPipelineTest, NonFiniteSamplesAreReplacedByZeroAndCounted) {
  AudioBuffer audio = ReadAudio(flight_->flight_dir / "array.wav");
  AudioBuffer zeroed = audio;
  const PoseLog poses = PoseLog::Load(flight_->flight_dir / "poses.csv");
  Rng rng(8);
  for (int k = 0; k < 25; ++k) {
    const size_t i = rng.Below(audio.samples.size());
    audio.samples[i] = k % 2 ? NAN : -INFINITY;
    zeroed.samples[i] = 0.0f;
  }
  const auto with_bad = Events(AlwaysTrigger(), 3, poses, audio);
  EXPECT_EQ(last_non_finite_, 25);
  EXPECT_EQ(with_bad, Events(AlwaysTrigger(), 3, poses, zeroed));
  EXPECT_EQ(last_non_finite_, 0);
  for (const auto& l : with_bad) EXPECT_EQ(l.find("null"), std::string::npos) << l;  // no NaN turned into JSON null
}

TEST_F(SearchPipelineTest, ObservingTriggersOnlyGivesOneDoaPerTrigger) {
  SearchOptions o = AlwaysTrigger();
  o.observe = "triggers";
  o.awake_seconds = 0;
  const auto lines = Events(o, 0);
  EXPECT_GE(Count(lines, "trigger"), 2);
  EXPECT_EQ(Count(lines, "doa"), Observable(lines, "trigger", o));
  for (const auto& l : lines) {
    if (l.find("\"type\":\"doa\"") != std::string::npos) {
      EXPECT_NE(l.find("\"from\":\"trigger\""), std::string::npos) << l;
    }
  }
  o.observe = "sometimes";
  test::ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"search.observe", "anomalous-windows|triggers", "sometimes"});
}

TEST_F(SearchPipelineTest, ATriggerWakesTheResponderForTheWindowsAroundIt) {
  // The threshold just below the highest score: one trigger. With 2 s awake, the Responder
  // observes the windows ending up to 2 s before it (retro, from the ring buffer), the
  // trigger's, and those ending up to 2 s after it (awake), whatever their scores.
  SearchOptions o;
  o.sentinel.threshold = 1e9;
  std::vector<std::pair<double, double>> scores;  // (end, d_re)
  for (const auto& l : Events(o, 0)) {
    const auto j = nlohmann::json::parse(l);
    if (j["type"] == "window") scores.emplace_back(j["clip_end_s"].get<double>(), j["d_re"].get<double>());
  }
  ASSERT_GE(scores.size(), 9u);
  // The highest-scoring window from the fourth on, so retro windows exist before it.
  const auto top = std::max_element(scores.begin() + 3, scores.end() - 2,
                                    [](const auto& a, const auto& b) { return a.second < b.second; });
  double others = 0;
  for (const auto& [end, d] : scores)
    if (end != top->first) others = std::max(others, d);
  if (!(others < top->second)) GTEST_SKIP() << "tiny model: no single highest window";
  o.sentinel.threshold = 0.5 * (top->second + others);
  o.awake_seconds = 2.0;  // the retroactive reach: min(awake, 3.1 s the 8 s ring holds beyond its needs)
  const auto lines = Events(o, 0);
  ASSERT_EQ(Count(lines, "trigger"), 1);
  std::map<std::string, std::vector<double>> from;
  for (const auto& l : lines) {
    const auto j = nlohmann::json::parse(l);
    if (j["type"] == "doa") from[j["from"].get<std::string>()].push_back(j["t_trig"].get<double>());
  }
  std::vector<double> want_retro, want_awake;
  for (const auto& [end, d] : scores) {
    if (end < top->first && end >= top->first - 2.0 - 1e-9 && end >= 1.0 - 1e-9) want_retro.push_back(end);
    if (end > top->first && end <= top->first + 2.0 + 1e-9) want_awake.push_back(end);
  }
  EXPECT_EQ(from["retro"], want_retro);
  EXPECT_EQ(from["trigger"], std::vector<double>{top->first});
  EXPECT_EQ(from["awake"], want_awake);
  EXPECT_TRUE(from["window"].empty()) << "no other window is anomalous";
  EXPECT_GE(want_retro.size(), 2u);
  EXPECT_GE(want_awake.size(), 2u);
  // Streaming equals offline here too, with a ring buffer short enough (6 s, a 1.6 s reach)
  // that the held background and the retroactive windows are read near its oldest end.
  o.ring_seconds = 6.0;
  const auto short_ring = Sorted(Events(o, 0));
  for (uint64_t seed : {4, 5}) EXPECT_EQ(Sorted(Events(o, seed)), short_ring) << "chunk seed " << seed;
  // Off: only the trigger's window.
  o.awake_seconds = 0;
  EXPECT_EQ(Count(Events(o, 0), "doa"), 1);
}

TEST_F(SearchPipelineTest, ThresholdAboveEveryScoreRaisesNothingAndLearnsTheBackground) {
  SearchOptions o;
  o.sentinel.threshold = 1e9;
  const auto lines = Events(o, 0);
  EXPECT_GT(Count(lines, "window"), 0);
  EXPECT_EQ(Count(lines, "trigger"), 0);
  EXPECT_EQ(Count(lines, "doa"), 0);
  // Every clip was cleared: all of the 6 s but the last clip still held back goes into the
  // noise estimate, in whole 1 s blocks.
  const ArrayConfig array = LoadOptionsFile<ArrayConfig>(flight_->array_config);
  const PoseLog poses = PoseLog::Load(flight_->flight_dir / "poses.csv");
  const AudioBuffer audio = ReadAudio(flight_->flight_dir / "array.wav");
  SearchPipeline pipeline(*model_, array, poses, o);
  pipeline.AcceptWaveform(audio.samples.data(), audio.frames());
  pipeline.InputFinished();
  EXPECT_GE(pipeline.background_seconds(), 4.0);
  EXPECT_LE(pipeline.background_seconds(), audio.frames() / static_cast<double>(array.sample_rate));
  // An always-anomalous stream leaves none.
  SearchPipeline anomalous(*model_, array, poses, AlwaysTrigger());
  anomalous.AcceptWaveform(audio.samples.data(), audio.frames());
  EXPECT_EQ(anomalous.background_seconds(), 0.0);
}

TEST_F(SearchPipelineTest, RingBufferTooShortForTheResponderIsAConfigError) {
  SearchOptions o = AlwaysTrigger();
  o.ring_seconds = 0.5;
  const ArrayConfig array = LoadOptionsFile<ArrayConfig>(flight_->array_config);
  const PoseLog poses = PoseLog::Load(flight_->flight_dir / "poses.csv");
  EXPECT_THROW(SearchPipeline(*model_, array, poses, o), ConfigError);
}

TEST_F(SearchPipelineTest, RunWritesEventsAndTheComputeComparison) {
  const fs::path out = dir_->path() / "events.jsonl";
  const std::string cfg = (test::SourceDir() / "configs" / "default.yaml").string();
  const auto r = test::RunCommand(Run("--array " + flight_->array_config.string() + " --input " +
                                      (flight_->flight_dir / "array.wav").string() + " --poses " +
                                      (flight_->flight_dir / "poses.csv").string() + " --config " + cfg +
                                      " --set search.sentinel.threshold=1e-9 --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("CPU seconds per flight second"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("always-on full-array Responder"), std::string::npos) << r.output;
  const std::string events = ReadTextFile(out);
  EXPECT_NE(events.find("\"type\":\"doa\""), std::string::npos);
  EXPECT_NE(events.find("\"type\":\"summary\""), std::string::npos);
  EXPECT_NE(events.find("\"always_on_responder\""), std::string::npos);
}

// Each bad input: exit 1, the message names what is wrong, no events file.
TEST_F(SearchPipelineTest, BadInputFailsNamingTheCulpritWithNoOutput) {
  const fs::path wav = flight_->flight_dir / "array.wav";
  const std::string poses_text = ReadTextFile(flight_->flight_dir / "poses.csv");
  std::vector<std::string> rows;
  std::istringstream in(poses_text);
  for (std::string l; std::getline(in, l);) rows.push_back(l);
  auto write_poses = [&](const std::string& name, const std::vector<std::string>& r) {
    std::string s;
    for (const auto& l : r) s += l + "\n";
    const fs::path p = dir_->path() / name;
    WriteTextFileAtomic(p, s);
    return p;
  };
  const fs::path short_log = write_poses("short.csv", std::vector<std::string>(rows.begin(), rows.begin() + rows.size() / 2));
  std::vector<std::string> swapped = rows;
  std::swap(swapped[5], swapped[6]);
  const fs::path unsorted = write_poses("unsorted.csv", swapped);
  std::vector<std::string> nan = rows;
  nan[7] = nan[7].substr(0, nan[7].find(',')) + ",nan,5,5,0,0,0";
  const fs::path with_nan = write_poses("nan.csv", nan);
  const fs::path four_mics = dir_->path() / "four.yaml";
  WriteTextFileAtomic(four_mics, "name: four\nsample_rate: 48000\nmics: [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [-0.1, 0, 0]]\n");

  struct Case {
    std::string what, array, poses, expect;
  };
  const std::string array = flight_->array_config.string(), poses = (flight_->flight_dir / "poses.csv").string();
  for (const Case& c : {Case{"pose log shorter than the audio", array, short_log.string(), "but the audio lasts"},
                        Case{"unsorted poses", array, unsorted.string(), "unsorted.csv"},
                        Case{"NaN pose", array, with_nan.string(), "nan.csv"},
                        Case{"channel count", four_mics.string(), poses, "7 channel(s), but the array"}}) {
    const fs::path out = dir_->path() / ("bad_" + std::to_string(c.what.size()) + ".jsonl");
    const auto r = test::RunCommand(Run("--array " + c.array + " --input " + wav.string() + " --poses " + c.poses +
                                        " --out " + out.string()));
    EXPECT_EQ(r.exit_code, 1) << c.what << ": " << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.what << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.what;
  }
}

}  // namespace
}  // namespace skyear
