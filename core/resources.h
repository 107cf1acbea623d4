// What the process has used so far, for the summaries commands print: CPU seconds (all
// threads, user + system) and peak resident memory.
#pragma once

namespace skyear {

// CPU time of the whole process (CLOCK_PROCESS_CPUTIME_ID), in seconds.
double ProcessCpuSeconds();
// Peak resident set size of the process so far (getrusage ru_maxrss), in MiB.
double PeakRssMib();

}  // namespace skyear
