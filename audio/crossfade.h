// The equal-power crossfade used wherever a background goes on into another piece of noise
// (the audio pool's continuations, the training mixer's switches).
#pragma once

#include <cstdint>

namespace skyear {

// Fades `outgoing` (in place) into `incoming` over n samples with cos/sin gains, so that the
// power of two uncorrelated noises stays constant through the fade. Gains are taken at sample
// centres, (i + 0.5) / n, so neither end is a pure copy of one side.
void EqualPowerCrossfade(float* outgoing, const float* incoming, int64_t n);

}  // namespace skyear
