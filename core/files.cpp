// Atomic output files (see files.h).
#include "core/files.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace skyear {
namespace fs = std::filesystem;

namespace {
std::atomic<unsigned> g_temp_counter{0};
}

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  // The rename at Commit() would replace a FIFO, a device or a socket by a regular file (as
  // root, /dev/full or /dev/null itself), and a folder cannot be replaced at all: refused
  // before anything is written.
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target_, ec);
  if (!ec && fs::exists(st)) {
    const fs::file_status to = fs::status(target_, ec);
    if (fs::is_directory(to)) throw OutputError(target_.string() + ": is a folder; expected a file name to write");
    if (!ec && !fs::is_regular_file(to))
      throw OutputError(target_.string() + ": is a special file (FIFO, device or socket); expected a regular file to write");
  }
  if (target_.has_parent_path()) EnsureDirectory(target_.parent_path());
  temp_ = target_;
  temp_ += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_temp_counter++);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::Commit() {
  std::error_code ec;
  fs::rename(temp_, target_, ec);
  if (ec) throw OutputError("cannot rename " + temp_.string() + " to " + target_.string() + ": " + ec.message());
  committed_ = true;
}

void RefuseOutputOverInput(const fs::path& input, const fs::path& output) {
  std::error_code ec;
  if (fs::exists(output, ec) && fs::equivalent(input, output, ec))
    throw OutputError(output.string() + ": is the input " + input.string() + "; choose another output (the input would be lost)");
}

void WriteBytes(const fs::path& path, const char* data, size_t size, const std::string& shown, const std::string& what) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  out.flush();
  if (!out) throw OutputError(shown + ": cannot write " + what + " (disk full or file size limit?): " + path.string());
}

void WriteTextFileAtomic(const fs::path& path, const std::string& contents) {
  AtomicFile file(path);
  WriteBytes(file.temp_path(), contents.data(), contents.size(), path.string(), "the file");
  file.Commit();
}

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void EnsureDirectory(const fs::path& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw OutputError("cannot create folder " + dir.string() + ": " + ec.message());
}

}  // namespace skyear
