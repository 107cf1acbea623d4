// Fuzzes `skyear evaluate-flight`'s readers and scoring: the input is an events log (JSON
// lines), a NUL byte, and a truth file (JSON), evaluated into a scratch folder.
#include <string>

#include "core/error.h"
#include "evaluation/flight_evaluation.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  skyear::fuzz::QuietEnvironment();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  const size_t nul = all.find('\0');
  const std::string events = all.substr(0, nul), truth = nul == std::string::npos ? std::string() : all.substr(nul + 1);
  try {
    skyear::EvaluateFlight(skyear::fuzz::WriteInput("events.jsonl", events), skyear::fuzz::WriteInput("truth.json", truth),
                           skyear::fuzz::ScratchDir() / "out");
  } catch (const skyear::Error&) {
  }
  return 0;
}
