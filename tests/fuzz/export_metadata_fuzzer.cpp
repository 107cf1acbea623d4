// Fuzzes the exported model's metadata (runtime/export_metadata), the part of a model archive
// the toolkit itself parses (the zip and TorchScript are LibTorch's).
#include <string>

#include "core/error.h"
#include "runtime/export_metadata.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  skyear::fuzz::QuietEnvironment();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const skyear::ExportMetadata m =
        skyear::ParseExportMetadata(std::string(reinterpret_cast<const char*>(data), size), "fuzz.pt");
    // What was accepted is what the runtime sizes its buffers from: it must be consistent.
    if (m.clip_samples != m.frontend.ClipSamples() || m.num_patches < 1 || !(m.norm_std > 0)) __builtin_trap();
  } catch (const skyear::Error&) {
  }
  return 0;
}
