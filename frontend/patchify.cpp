// Patch layout conversion (see patchify.h).
#include "frontend/patchify.h"

namespace skyear {

namespace {
template <bool kToPatches>
void Convert(const PatchGrid& g, const float* src, float* dst) {
  const int p = g.patch, t_total = g.time_patches * p;
  for (int fi = 0; fi < g.freq_patches; ++fi)
    for (int ti = 0; ti < g.time_patches; ++ti) {
      const int n = fi * g.time_patches + ti;
      for (int pf = 0; pf < p; ++pf)
        for (int pt = 0; pt < p; ++pt) {
          const size_t pixel = static_cast<size_t>(fi * p + pf) * t_total + ti * p + pt;
          const size_t in_patch = static_cast<size_t>(n) * p * p + pf * p + pt;
          if (kToPatches) dst[in_patch] = src[pixel];
          else dst[pixel] = src[in_patch];
        }
    }
}
}  // namespace

std::vector<float> Patchify(const PatchGrid& grid, const float* image) {
  std::vector<float> out(static_cast<size_t>(grid.num_patches()) * grid.patch_dim());
  Convert<true>(grid, image, out.data());
  return out;
}

std::vector<float> Unpatchify(const PatchGrid& grid, const float* patches) {
  std::vector<float> out(static_cast<size_t>(grid.num_patches()) * grid.patch_dim());
  Convert<false>(grid, patches, out.data());
  return out;
}

}  // namespace skyear
