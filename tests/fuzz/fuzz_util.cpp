// Scratch files for the fuzz harnesses (see fuzz_util.h).
#include "tests/fuzz/fuzz_util.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include <spdlog/spdlog.h>

namespace skyear::fuzz {
namespace fs = std::filesystem;

namespace {
struct Scratch {
  fs::path path = fs::temp_directory_path() / ("skyear-fuzz-" + std::to_string(::getpid()));
  Scratch() { fs::create_directories(path); }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};
}  // namespace

const fs::path& ScratchDir() {
  static const Scratch scratch;
  return scratch.path;
}

fs::path WriteInput(const std::string& name, const uint8_t* data, size_t size) {
  const fs::path p = ScratchDir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw std::runtime_error("fuzz harness: cannot write " + p.string());
  return p;
}

fs::path WriteInput(const std::string& name, const std::string& bytes) {
  return WriteInput(name, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

void QuietEnvironment() {
  spdlog::set_level(spdlog::level::off);
  ::setenv("PATH", "/nonexistent", 1);
}

}  // namespace skyear::fuzz
