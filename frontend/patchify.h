// Patchify an F x T log-Mel image into N = (F/P)(T/P) patches of P*P values and back
// (order in frontend_options.h, PatchGrid).
#pragma once

#include <vector>

#include "frontend/frontend_options.h"

namespace skyear {

// image: [F x T] row-major -> patches: [N x P*P].
std::vector<float> Patchify(const PatchGrid& grid, const float* image);
// patches: [N x P*P] -> image: [F x T].
std::vector<float> Unpatchify(const PatchGrid& grid, const float* patches);

}  // namespace skyear
