// Fuzzes the corpus manifest reader (datasets/corpus LoadManifest) with the manifest's
// folder holding one real file, so rows can also resolve.
#include <fstream>

#include "core/error.h"
#include "datasets/corpus.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  skyear::fuzz::QuietEnvironment();
  std::filesystem::create_directories(skyear::fuzz::ScratchDir() / "uav");
  std::ofstream(skyear::fuzz::ScratchDir() / "uav" / "a.wav") << "RIFF";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const skyear::Corpus c = skyear::LoadManifest(skyear::fuzz::WriteInput("manifest.csv", data, size));
    for (const auto& e : c.entries)
      if (e.file.empty()) __builtin_trap();  // refused by the reader
  } catch (const skyear::Error&) {
  }
  return 0;
}
