// Test helpers (see test_util.h).
#include "tests/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <clocale>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace skyear::test {
namespace fs = std::filesystem;

fs::path SourceDir() { return SKYEAR_SOURCE_DIR; }
fs::path FixtureDir() { return SourceDir() / "tests" / "fixtures"; }

fs::path DevDataDir() {
  const char* off = std::getenv("SKYEAR_TEST_NO_DEV_DATA");
  if (off && *off) return fs::path();
  const fs::path p = fs::weakly_canonical(fs::path(SKYEAR_DEV_DATA_DIR));
  std::error_code ec;
  return fs::exists(p / "manifest.csv", ec) ? p : fs::path();
}

fs::path SkyearBinary() { return SKYEAR_BINARY; }

namespace {
std::atomic<int> g_counter{0};
}

const TestCorpus& AnyCorpus() {
  static std::mutex mu;
  static std::unique_ptr<TempDir> dir;  // destroyed at exit, taking the synthetic corpus with it
  static TestCorpus corpus;
  std::lock_guard<std::mutex> lock(mu);
  if (!corpus.manifest.empty()) return corpus;
  const fs::path dev = DevDataDir();
  if (!dev.empty()) {
    corpus.manifest = dev / "manifest.csv";
    return corpus;
  }
  dir = std::make_unique<TempDir>();
  const std::string cmd = SkyearBinary().string() + " --threads 1 --log-level warn synth-corpus --out " + (dir->path() / "corpus").string();
  const CommandResult r = RunCommand(cmd);
  if (r.exit_code != 0) throw std::runtime_error(cmd + "\n" + r.output);
  corpus.manifest = dir->path() / "corpus" / "manifest.csv";
  corpus.synthetic = true;
  return corpus;
}

TempDir::TempDir() {
  path_ = fs::temp_directory_path() /
          ("skyear-test-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

ScopedCommaDecimalLocale::ScopedCommaDecimalLocale() {
  const char* now = std::setlocale(LC_NUMERIC, nullptr);
  previous_ = now ? now : "C";
  if (std::setlocale(LC_NUMERIC, "de_DE.UTF-8") == nullptr) {
    // Compiled once per test process into a folder kept until exit (glibc maps its files).
    struct LocaleDir {
      fs::path path = fs::temp_directory_path() / ("skyear-locale-" + std::to_string(::getpid()));
      ~LocaleDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
      }
    };
    static const LocaleDir locale_dir;
    const fs::path& dir = locale_dir.path;
    std::error_code ec;
    if (!fs::exists(dir / "de_DE.UTF-8", ec)) {
      fs::create_directories(dir, ec);
      RunCommand("localedef -i de_DE -f UTF-8 '" + (dir / "de_DE.UTF-8").string() + "'");
    }
    ::setenv("LOCPATH", dir.c_str(), 1);
    if (std::setlocale(LC_NUMERIC, "de_DE.UTF-8") == nullptr) return;
  }
  // Only a locale whose decimal point really is ',' makes the test mean anything.
  available_ = std::strtod("1,5", nullptr) == 1.5;
}

ScopedCommaDecimalLocale::~ScopedCommaDecimalLocale() { std::setlocale(LC_NUMERIC, previous_.c_str()); }

CommandResult RunCommand(const std::string& command) {
  CommandResult r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) throw std::runtime_error("popen failed: " + command);
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string PythonWith(const std::vector<std::string>& modules) {
  static std::mutex mu;
  static std::map<std::string, bool> cache;
  std::string imports;
  for (const auto& m : modules) imports += (imports.empty() ? "" : ", ") + m;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(imports);
  if (it == cache.end()) {
    const auto r = RunCommand("/usr/bin/python3 -c 'import " + imports + "'");
    it = cache.emplace(imports, r.exit_code == 0).first;
  }
  return it->second ? "/usr/bin/python3" : "";
}

TinyFlight MakeTinyFlight(const std::filesystem::path& dir) {
  TinyFlight t;
  const std::string skyear = SkyearBinary().string() + " --threads 1 --log-level warn ";
  const std::filesystem::path configs = SourceDir() / "configs";
  const std::string cfg = (configs / "default.yaml").string();
  t.manifest = dir / "corpus" / "manifest.csv";
  t.model = dir / "tiny.pt";
  t.flight_dir = dir / "flight";
  t.array_config = configs / "arrays" / "circular7.yaml";
  const std::filesystem::path run = dir / "run", flight_yaml = dir / "flight.yaml";
  {
    std::ofstream f(flight_yaml);
    // Three 2 s hovers 5 m above a victim 5 m off the track, as the desert flyover passes it.
    f << "base_config: " << cfg << "\nscenario: " << (configs / "scenarios" / "desert.yaml").string()
      << "\narray: " << t.array_config.string()
      << "\ntrajectory:\n  waypoints_m: [[-10, 5, 5], [10, 5, 5]]\n  spacing_m: 10\n  hover_seconds: 2\n";
  }
  for (const std::string& cmd :
       {skyear + "synth-corpus --seconds 24 --out " + (dir / "corpus").string(),
        skyear + "train --config " + cfg + " --manifest " + t.manifest.string() +
            " --scenario desert --model tiny --epochs 1 --seed 4 --set train.samples_per_epoch=64"
            " --set train.batch_size=32 --set train.validation_samples=32 --set train.warmup_epochs=1 --out " + run.string(),
        skyear + "calibrate --checkpoint " + run.string() + " --config " + cfg + " --manifest " + t.manifest.string() +
            " --set calibrate.victims_per_height=2 --set calibrate.victim_free=4",
        skyear + "export --checkpoint " + run.string() + " --out " + t.model.string(),
        skyear + "simulate-flight --config " + flight_yaml.string() + " --manifest " + t.manifest.string() + " --seed 5 --out " +
            t.flight_dir.string()}) {
    const CommandResult r = RunCommand(cmd);
    if (r.exit_code != 0) throw std::runtime_error(cmd + "\n" + r.output);
  }
  return t;
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

std::vector<float> ReadFloat32File(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  in.seekg(0, std::ios::end);
  const auto size = static_cast<size_t>(in.tellg());
  in.seekg(0);
  std::vector<float> v(size / sizeof(float));
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
  return v;
}

void WriteFloat32File(const fs::path& path, const std::vector<float>& values) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(float)));
}

}  // namespace skyear::test
