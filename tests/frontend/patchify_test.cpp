// Tests for frontend/patchify and PatchGrid: documented order, round trip, config errors.
#include "frontend/patchify.h"

#include <gtest/gtest.h>

#include <numeric>

#include "core/error.h"

namespace skyear {
namespace {

TEST(PatchifyTest, DefaultGridHas96Patches) {
  const PatchGrid g = PatchGrid::From(FrontendOptions{}, PatchOptions{});
  EXPECT_EQ(g.freq_patches, 8);
  EXPECT_EQ(g.time_patches, 12);
  EXPECT_EQ(g.num_patches(), 96);
  EXPECT_EQ(g.patch_dim(), 64);
}

TEST(PatchifyTest, OrderIsFrequencyMajorAndRowMajorInsidePatches) {
  FrontendOptions f;
  f.mel.n_mels = 4;
  f.n_frames = 6;
  PatchOptions p;
  p.size = 2;
  const PatchGrid g = PatchGrid::From(f, p);  // 2 x 3 patches of 2 x 2
  std::vector<float> image(24);
  std::iota(image.begin(), image.end(), 0.0f);  // value = mel * 6 + frame
  const auto patches = Patchify(g, image.data());
  // Patch 1 = mel rows 0-1, frames 2-3; patch 3 = mel rows 2-3, frames 0-1.
  EXPECT_EQ(std::vector<float>(patches.begin() + 4, patches.begin() + 8), (std::vector<float>{2, 3, 8, 9}));
  EXPECT_EQ(std::vector<float>(patches.begin() + 12, patches.begin() + 16), (std::vector<float>{12, 13, 18, 19}));
  EXPECT_EQ(Unpatchify(g, patches.data()), image);
}

TEST(PatchifyTest, PatchNotDividingFIsAnErrorNamingBothNumbers) {
  FrontendOptions f;  // F = 64, T = 96
  PatchOptions p;
  p.size = 12;
  try {
    PatchGrid::From(f, p);
    FAIL();
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("P = 12"), std::string::npos) << m;
    EXPECT_NE(m.find("F = 64"), std::string::npos) << m;
    EXPECT_NE(m.find("T = 96"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace skyear
