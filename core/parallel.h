// A minimal parallel-for over [0, n) on std::threads: indices are handed out one at a time,
// the first exception stops the work and is rethrown in the caller, and an optional
// Progress is updated while the workers run.
#pragma once

#include <cstdint>
#include <functional>

#include "core/logging.h"

namespace skyear {

// threads <= 0: all cores. body(i) must be safe to call concurrently for different i.
void ParallelFor(int64_t n, int threads, const std::function<void(int64_t)>& body, Progress* progress = nullptr);

}  // namespace skyear
