// Shared by the libFuzzer harnesses: a scratch folder per process and input bytes written to
// a file in it (the toolkit's readers take paths, as users give them). Harnesses call only
// the reader under test and treat skyear::Error as the expected answer to bad input; anything
// else that escapes (another exception, a crash, a sanitizer report) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace skyear::fuzz {

// <tmp>/skyear-fuzz-<pid>, created on first use, removed at exit.
const std::filesystem::path& ScratchDir();

// Writes `size` bytes to ScratchDir()/name and returns the path.
std::filesystem::path WriteInput(const std::string& name, const uint8_t* data, size_t size);
std::filesystem::path WriteInput(const std::string& name, const std::string& bytes);

// Silences spdlog (a warning per input would dominate the run) and hides gnuplot from PATH.
void QuietEnvironment();

}  // namespace skyear::fuzz
