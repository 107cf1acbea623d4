// The main() of the LibTorch benchmarks (train_bench, sentinel_bench): glibc's allocator is
// tuned as the `skyear` program tunes it, so they measure what it does
// (SKYEAR_DEFAULT_MALLOC=1 measures glibc's defaults instead).
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "core/allocator.h"

int main(int argc, char** argv) {
  if (!std::getenv("SKYEAR_DEFAULT_MALLOC")) skyear::TuneAllocatorForTensors();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
