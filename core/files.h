// Atomic output files: everything is written to a temporary file beside the target and
// renamed into place only when complete, so a failed run never leaves a half-written file.
#pragma once

#include <filesystem>
#include <string>

namespace skyear {

// A temporary path beside `target` ("<target>.tmp-<pid>-<n>"); commit renames it onto `target`.
// If Commit() is never called the destructor removes the temporary file. A target that is (or
// links to) a folder or a special file (FIFO, device, socket) is refused with OutputError.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// Throws OutputError when `output` is the same file as `input` (also through links): writing
// it would destroy the input (`features --input X.wav --output X.wav`).
void RefuseOutputOverInput(const std::filesystem::path& input, const std::filesystem::path& output);

// Writes `size` bytes to `path` (in place: give it an AtomicFile's temp_path()) through a
// checked stream. Throws OutputError "<shown>: cannot write <what> (disk full or file size
// limit?): <path>" when the file cannot be opened, written or flushed. For archives built in
// memory first: LibTorch's and HDF5's own writers crash on such a failure.
void WriteBytes(const std::filesystem::path& path, const char* data, size_t size, const std::string& shown,
                const std::string& what);

// Writes `contents` to `path` atomically. Creates parent folders.
void WriteTextFileAtomic(const std::filesystem::path& path, const std::string& contents);

// Reads a whole text file; throws InputError naming the file if it cannot.
std::string ReadTextFile(const std::filesystem::path& path);

// Creates `dir` (and parents); throws OutputError naming it if that fails.
void EnsureDirectory(const std::filesystem::path& dir);

}  // namespace skyear
