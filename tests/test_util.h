// Helpers shared by the tests: fixture and data locations, temporary folders, running
// the `skyear` binary or the Python reference peer.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace skyear::test {

std::filesystem::path SourceDir();
std::filesystem::path FixtureDir();  // tests/fixtures
// ../shared/data/dev beside the checkout; empty if it is not there, or if the environment
// sets SKYEAR_TEST_NO_DEV_DATA (to run the fallbacks below on a machine that has it).
std::filesystem::path DevDataDir();
// For tests that need a corpus but not specifically the real recordings: the development
// recordings' manifest when DevDataDir() has one, else the built-in synthetic corpus
// (`skyear synth-corpus`, 40 s per class, seed 0), written once per test process into a
// temporary folder removed at exit. Tests using it depend on the skyear target. Throws
// std::runtime_error with the command's output if the corpus cannot be written.
struct TestCorpus {
  std::filesystem::path manifest;
  bool synthetic = false;
  std::string Describe() const { return (synthetic ? "synthetic corpus " : "development recordings ") + manifest.string(); }
};
const TestCorpus& AnyCorpus();
std::filesystem::path SkyearBinary();

// A fresh, empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
CommandResult RunCommand(const std::string& command);

// "/usr/bin/python3" when Debian's python3 can import every listed module, else empty.
std::string PythonWith(const std::vector<std::string>& modules);

// A tiny desert model trained 1 epoch on the synthetic corpus, calibrated on a small set and
// exported, plus a short simulated flight over a victim from that corpus, all in `dir`
// through the `skyear` program (~30 s). Paths of what it made; throws std::runtime_error
// with the failing command's output.
struct TinyFlight {
  std::filesystem::path manifest, model, flight_dir, array_config;
};
TinyFlight MakeTinyFlight(const std::filesystem::path& dir);

// Expects f() to throw an E whose message contains every one of `texts`.
template <class E>
void ExpectThrowNaming(const std::function<void()>& f, const std::vector<std::string>& texts) {
  try {
    f();
    ADD_FAILURE() << "expected an exception naming '" << texts.front() << "'";
  } catch (const E& e) {
    for (const auto& text : texts) EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}
template <class E>
void ExpectThrowNaming(const std::function<void()>& f, const char* text) {
  ExpectThrowNaming<E>(f, std::vector<std::string>{text});
}

// Switches the C library's LC_NUMERIC (what strtod and printf read) to a comma-decimal
// locale for the object's lifetime, so readers can be shown not to depend on it. de_DE.UTF-8
// is used if the system has it, else compiled into a temporary folder with `localedef`
// (Debian's `locales` package) and found through LOCPATH. available() is false when neither
// works; the test should then skip.
class ScopedCommaDecimalLocale {
 public:
  ScopedCommaDecimalLocale();
  ~ScopedCommaDecimalLocale();
  ScopedCommaDecimalLocale(const ScopedCommaDecimalLocale&) = delete;
  ScopedCommaDecimalLocale& operator=(const ScopedCommaDecimalLocale&) = delete;
  bool available() const { return available_; }

 private:
  std::string previous_;
  bool available_ = false;
};

void WriteBytes(const std::filesystem::path& path, const std::string& bytes);
std::vector<float> ReadFloat32File(const std::filesystem::path& path);
void WriteFloat32File(const std::filesystem::path& path, const std::vector<float>& values);

}  // namespace skyear::test
