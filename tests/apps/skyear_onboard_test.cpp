// Tests for apps/skyear_onboard (the flight program) on a short simulated flight with a tiny
// exported model: it writes the events `skyear run` writes, from a file, from raw PCM on
// standard input and with poses streamed through a FIFO; a `kill -9` mid-stream leaves every
// event emitted before it, each line whole JSON; bad input at the boundary (a truncated
// WAV, a stream ending mid-frame, NaN samples, pose rows going back in time, a pose gap) is
// named and counted, never a crash. Also: the program links no HDF5, Gloo, training or
// calibration code, and the installed runtime builds an outside consumer (examples/onboard).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "audio/audio_file.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Every event line but the summary (which says which program made it and how fast).
std::vector<std::string> Events(const fs::path& file) {
  std::vector<std::string> out;
  for (const auto& l : Lines(ReadTextFile(file)))
    if (l.find("\"type\":\"summary\"") == std::string::npos) out.push_back(l);
  return out;
}

int Count(const std::vector<std::string>& lines, const std::string& type) {
  int n = 0;
  for (const auto& l : lines) n += l.find("\"type\":\"" + type + "\"") != std::string::npos ? 1 : 0;
  return n;
}

nlohmann::json Summary(const fs::path& file) {
  const auto lines = Lines(ReadTextFile(file));
  return lines.empty() ? nlohmann::json() : nlohmann::json::parse(lines.back());
}

class SkyearOnboardTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    flight_ = new test::TinyFlight(test::MakeTinyFlight(dir_->path()));
    // The reference: skyear run on the same flight; every window triggers (subject to the
    // refractory period), so the Responder and the localiser run whatever the tiny model scores.
    const auto r = test::RunCommand(test::SkyearBinary().string() + " --threads 1 --log-level warn run --model " +
                                    flight_->model.string() + " --array " + flight_->array_config.string() + " --input " +
                                    Wav().string() + " --poses " + Poses().string() + " --config " + Config() +
                                    " --set search.sentinel.threshold=1e-9 --no-always-on --out " +
                                    (dir_->path() / "run.jsonl").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    reference_ = new std::vector<std::string>(Events(dir_->path() / "run.jsonl"));
    // The recording as raw f32le, as an audio service would pipe it.
    const AudioBuffer audio = ReadAudio(Wav());
    test::WriteFloat32File(dir_->path() / "array.f32", audio.samples);
  }
  static void TearDownTestSuite() {
    delete reference_;
    delete flight_;
    delete dir_;
  }

  static fs::path Wav() { return flight_->flight_dir / "array.wav"; }
  static fs::path Poses() { return flight_->flight_dir / "poses.csv"; }
  static std::string Config() { return (test::SourceDir() / "configs" / "default.yaml").string(); }
  // skyear-onboard with the model, array and options of the reference.
  static std::string Onboard(const std::string& args) {
    return std::string(SKYEAR_ONBOARD_BINARY) + " --log-level warn --model " + flight_->model.string() + " --array " +
           flight_->array_config.string() + " --config " + Config() + " --set sentinel.threshold=1e-9 " + args;
  }
  static fs::path Out(const std::string& name) { return dir_->path() / name; }

  static test::TempDir* dir_;
  static test::TinyFlight* flight_;
  static std::vector<std::string>* reference_;
};
test::TempDir* SkyearOnboardTest::dir_ = nullptr;
test::TinyFlight* SkyearOnboardTest::flight_ = nullptr;
std::vector<std::string>* SkyearOnboardTest::reference_ = nullptr;

TEST_F(SkyearOnboardTest, FromAFileItWritesTheEventsOfSkyearRun) {
  ASSERT_GE(Count(*reference_, "doa"), 2);
  const auto r = test::RunCommand(Onboard("--input " + Wav().string() + " --poses " + Poses().string() + " --events " +
                                          Out("file.jsonl").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Events(Out("file.jsonl")), *reference_);
  const auto s = Summary(Out("file.jsonl"));
  EXPECT_EQ(s["type"], "summary");
  EXPECT_EQ(s["doas"].get<int>(), Count(*reference_, "doa"));
  EXPECT_EQ(s["no_pose_windows"].get<int>(), 0);
}

TEST_F(SkyearOnboardTest, FromStdinWithPosesStreamedThroughAFifoItWritesTheSameEvents) {
  const fs::path fifo = Out("poses.fifo");
  const auto r = test::RunCommand("(mkfifo " + fifo.string() + " && (cat " + Poses().string() + " > " + fifo.string() +
                                  " &) && " + Onboard("--stdin --format f32le --pose-stream " + fifo.string() + " --events " +
                                                      Out("stdin.jsonl").string()) +
                                  " < " + (dir_->path() / "array.f32").string() + ")");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Events(Out("stdin.jsonl")), *reference_);
  const auto s = Summary(Out("stdin.jsonl"));
  EXPECT_NE(s["input"].get<std::string>().find("stdin (f32le, 7 ch at 48000 Hz)"), std::string::npos) << s.dump();
  EXPECT_EQ(s["pose_rows"].get<int>() + 1, static_cast<int>(Lines(ReadTextFile(Poses())).size()));
  EXPECT_EQ(s["pose_timeouts"].get<int>(), 0);
}

// The audio arrives through a FIFO and stops half-way (the feeder then sleeps), as a live
// stream would; once events are in the file the program is killed with SIGKILL.
TEST_F(SkyearOnboardTest, KillDashNineLeavesEveryEventEmittedBeforeItWhole) {
  const fs::path audio_fifo = Out("audio.fifo"), events = Out("killed.jsonl"), pid = Out("onboard.pid"),
                 feeder = Out("feeder.pid");
  const auto raw = ReadTextFile(dir_->path() / "array.f32");
  test::WriteBytes(Out("first_half.f32"), raw.substr(0, raw.size() / 2 / 28 * 28));
  const auto started = test::RunCommand(
      "(mkfifo " + audio_fifo.string() + " && ((cat " + Out("first_half.f32").string() + "; sleep 60) > " + audio_fifo.string() +
      " 2>/dev/null & echo $! > " + feeder.string() + ") && (" +
      Onboard("--stdin --format f32le --poses " + Poses().string() + " --events " + events.string()) + " < " +
      audio_fifo.string() + " > /dev/null 2>&1 & echo $! > " + pid.string() + "))");
  ASSERT_EQ(started.exit_code, 0) << started.output;
  size_t seen = 0;
  for (int i = 0; i < 600 && seen < 6; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (fs::exists(events)) seen = Lines(ReadTextFile(events)).size();
  }
  ASSERT_GE(seen, 6u) << "no events within 60 s";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let it sit mid-stream, blocked on its input
  test::RunCommand("kill -9 $(cat " + pid.string() + "); kill $(cat " + feeder.string() + ")");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::string text = ReadTextFile(events);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');  // the last line is whole
  const auto lines = Lines(text);
  for (const auto& l : lines) EXPECT_NO_THROW(nlohmann::json::parse(l)) << l;
  EXPECT_EQ(lines.back().find("summary"), std::string::npos);  // killed before its end
  // Every event the first half raised is there, in the order of the full run.
  ASSERT_LE(lines.size(), reference_->size());
  EXPECT_EQ(lines, std::vector<std::string>(reference_->begin(), reference_->begin() + static_cast<ptrdiff_t>(lines.size())));
}

TEST_F(SkyearOnboardTest, BadInputAtTheBoundaryIsNamedAndCounted) {
  const std::string poses = " --poses " + Poses().string();
  {  // a WAV whose header promises more frames than the file holds
    const std::string wav = ReadTextFile(Wav());
    test::WriteBytes(Out("truncated.wav"), wav.substr(0, wav.size() * 2 / 3));
    const auto r = test::RunCommand(Onboard("--input " + Out("truncated.wav").string() + poses + " --events " +
                                            Out("truncated.jsonl").string()));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("truncated.wav: truncated or mislabelled: the header disagrees with the file"), std::string::npos)
        << r.output;
    const AudioBuffer whole = ReadAudio(Wav());
    const double seconds = static_cast<double>(whole.frames()) / whole.sample_rate;
    EXPECT_NEAR(Summary(Out("truncated.jsonl"))["audio_seconds"].get<double>(), seconds * 2 / 3, 0.05);
  }
  {  // a stdin stream that ends inside a frame
    const std::string raw = ReadTextFile(dir_->path() / "array.f32");
    test::WriteBytes(Out("partial.f32"), raw + std::string(5, '\0'));
    const auto r = test::RunCommand(Onboard("--stdin --format f32le" + poses + " --events " + Out("partial.jsonl").string()) +
                                    " < " + Out("partial.f32").string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("stdin: the stream ended inside a frame: its last 5 byte(s) of a 28-byte frame are dropped"),
              std::string::npos)
        << r.output;
    EXPECT_EQ(Summary(Out("partial.jsonl"))["truncated_bytes"].get<int>(), 5);
    EXPECT_EQ(Events(Out("partial.jsonl")), *reference_);
  }
  {  // NaN and inf samples
    std::vector<float> samples = test::ReadFloat32File(dir_->path() / "array.f32");
    for (size_t i = 1000; i < samples.size(); i += 50000) samples[i] = i % 2 ? NAN : INFINITY;
    test::WriteFloat32File(Out("nan.f32"), samples);
    const auto r = test::RunCommand(Onboard("--stdin --format f32le" + poses + " --events " + Out("nan.jsonl").string()) +
                                    " < " + Out("nan.f32").string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("non-finite input sample"), std::string::npos) << r.output;
    EXPECT_EQ(Summary(Out("nan.jsonl"))["non_finite_samples"].get<int64_t>(),
              static_cast<int64_t>((samples.size() - 1000 + 49999) / 50000));
  }
  {  // a pose stream with a row going back in time, then a 2 s gap
    std::vector<std::string> rows = Lines(ReadTextFile(Poses()));
    std::string text;
    for (size_t i = 0; i < rows.size(); ++i) {
      const double t = i == 0 ? 0 : std::stod(rows[i].substr(0, rows[i].find(',')));
      if (i > 0 && t > 2.0 && t < 4.0) continue;  // the gap
      text += rows[i] + "\n";
      if (i == 20) text += "0.001,0,0,5,0,0,0\n";  // back in time
    }
    WriteTextFileAtomic(Out("gappy.csv"), text);
    const fs::path fifo = Out("gappy.fifo");
    const auto r = test::RunCommand("(mkfifo " + fifo.string() + " && (cat " + Out("gappy.csv").string() + " > " +
                                    fifo.string() + " &) && " +
                                    Onboard("--input " + Wav().string() + " --pose-stream " + fifo.string() +
                                            " --pose-max-gap 0.5 --events " + Out("gappy.jsonl").string()) +
                                    ")");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("does not come after the previous row's t"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("row skipped"), std::string::npos) << r.output;
    const auto s = Summary(Out("gappy.jsonl"));
    EXPECT_EQ(s["pose_rows_rejected"].get<int>(), 1);
    EXPECT_GE(s["no_pose_windows"].get<int>(), 2);
    for (const auto& l : Events(Out("gappy.jsonl"))) {
      const auto j = nlohmann::json::parse(l);
      if (j["type"] != "doa") continue;
      const double centre = 0.5 * (j["window_start_s"].get<double>() + j["window_end_s"].get<double>());
      EXPECT_FALSE(centre > 2.0 + 0.05 && centre < 4.0 - 0.05) << "a DoA inside the pose gap: " << l;
    }
  }
  {  // an events file over an input: refused before anything is written
    test::WriteBytes(Out("poses_copy.csv"), ReadTextFile(Poses()));
    const auto r = test::RunCommand(Onboard("--input " + Wav().string() + " --poses " + Out("poses_copy.csv").string() +
                                            " --events " + Out("poses_copy.csv").string()));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("is the input"), std::string::npos) << r.output;
    EXPECT_EQ(ReadTextFile(Out("poses_copy.csv")), ReadTextFile(Poses()));
  }
  {  // usage: no audio source, two pose sources
    const auto r = test::RunCommand(Onboard("--poses " + Poses().string() + " --pose-stream x --events " + Out("u.jsonl").string()));
    EXPECT_EQ(r.exit_code, 2) << r.output;
  }
}

// configs/onboard.yaml is the flight program's own copy of the search options: it must say
// what default.yaml's search: section says.
TEST(SkyearOnboardConfigTest, OnboardYamlHoldsTheSearchSectionOfTheDefaultConfig) {
  const YAML::Node onboard = YAML::LoadFile((test::SourceDir() / "configs" / "onboard.yaml").string());
  const YAML::Node search = YAML::LoadFile((test::SourceDir() / "configs" / "default.yaml").string())["search"];
  EXPECT_EQ(YAML::Dump(onboard), YAML::Dump(search));
}

// Debian's libtorch_cpu.so itself needs libgloo, and through OpenCV and GDAL libhdf5, so ldd
// lists both whatever links LibTorch; what the program asks for itself (its NEEDED entries)
// has neither, and no training or calibration symbol is in it.
TEST_F(SkyearOnboardTest, ItLinksNoHdf5GlooTrainingOrCalibrationCode) {
  const auto needed = test::RunCommand(std::string("readelf -d ") + SKYEAR_ONBOARD_BINARY + " | grep NEEDED");
  ASSERT_EQ(needed.exit_code, 0) << needed.output;
  EXPECT_NE(needed.output.find("libtorch_cpu"), std::string::npos) << needed.output;
  for (const char* lib : {"hdf5", "gloo"}) EXPECT_EQ(needed.output.find(lib), std::string::npos) << lib << "\n" << needed.output;
  const auto symbols = test::RunCommand(std::string("nm -C ") + SKYEAR_ONBOARD_BINARY + " | grep -c 'skyear::Trainer\\|skyear::Calibrat' || true");
  EXPECT_EQ(std::stoi(symbols.output), 0) << symbols.output;
}

// cmake --install, then examples/onboard configured and built against the installed tree
// only (find_package(SkyEar)), and run on the flight: it prints the reference's events.
TEST_F(SkyearOnboardTest, TheInstalledRuntimeBuildsAndRunsAnOutsideConsumer) {
  const fs::path prefix = Out("prefix"), build = Out("example-build");
  const auto install = test::RunCommand("cmake --install " + std::string(SKYEAR_BUILD_DIR) + " --prefix " + prefix.string());
  ASSERT_EQ(install.exit_code, 0) << install.output;
  for (const char* f : {"lib/cmake/SkyEar/SkyEarConfig.cmake", "lib/cmake/SkyEar/SkyEarConfigVersion.cmake",
                        "lib/libskyear_runtime.a", "include/skyear/runtime/search_pipeline.h", "bin/skyear-onboard"})
    EXPECT_TRUE(fs::exists(prefix / f)) << f;
  EXPECT_FALSE(fs::exists(prefix / "lib/libskyear_train.a"));
  EXPECT_FALSE(fs::exists(prefix / "include/skyear/train"));
  const auto configure = test::RunCommand("cmake -S " + (test::SourceDir() / "examples" / "onboard").string() + " -B " +
                                          build.string() + " -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=" +
                                          prefix.string());
  ASSERT_EQ(configure.exit_code, 0) << configure.output;
  const auto compile = test::RunCommand("cmake --build " + build.string());
  ASSERT_EQ(compile.exit_code, 0) << compile.output;
  // The example runs the pipeline with the default options (the calibrated threshold).
  const auto ref = test::RunCommand(test::SkyearBinary().string() + " --threads 1 --log-level warn run --model " +
                                    flight_->model.string() + " --array " + flight_->array_config.string() + " --input " +
                                    Wav().string() + " --poses " + Poses().string() + " --no-always-on --out " +
                                    Out("run_default.jsonl").string());
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  const auto run = test::RunCommand("cd " + build.string() + " && ./onboard_example " + flight_->model.string() + " " +
                                    flight_->array_config.string() + " " + Wav().string() + " " + Poses().string() +
                                    " 2>/dev/null");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  std::vector<std::string> printed;  // its events; the runtime's log lines go to stdout too
  for (const auto& l : Lines(run.output))
    if (!l.empty() && l[0] == '{') printed.push_back(l);
  EXPECT_EQ(printed, Events(Out("run_default.jsonl")));
}

}  // namespace
}  // namespace skyear
