// glibc malloc tuning for tensor workloads. By default glibc serves blocks above a dynamic
// threshold with mmap and returns freed heap tops to the kernel, so every training step maps,
// faults in and unmaps its multi-megabyte activations again. Keeping blocks up to 32 MiB on
// the heap and trimming only above 1 GiB made a ref-preset training step 1.4x faster here
// (59 -> 84 samples/s, bench/train_bench, 2 threads).
#pragma once

namespace skyear {

// Call once at program start, before threads are created. Returns false if glibc refused.
bool TuneAllocatorForTensors();

}  // namespace skyear
