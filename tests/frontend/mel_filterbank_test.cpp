// Tests for frontend/mel_filterbank: scales invert, triangles have the expected shape.
#include "frontend/mel_filterbank.h"

#include <gtest/gtest.h>

#include <cmath>

namespace skyear {
namespace {

TEST(MelFilterbankTest, ScalesInvertAndAnchor) {
  for (const char* scale : {"htk", "slaney"})
    for (double hz : {0.0, 125.0, 999.0, 1000.0, 4000.0, 8000.0})
      EXPECT_NEAR(MelToHz(HzToMel(hz, scale), scale), hz, 1e-6) << scale << " " << hz;
  EXPECT_NEAR(HzToMel(1000.0, "htk"), 1000.0, 0.05);   // HTK: 1000 Hz ~ 1000 mel
  EXPECT_NEAR(HzToMel(1000.0, "slaney"), 15.0, 1e-12);  // Slaney: linear 200/3 Hz per mel below 1 kHz
}

TEST(MelFilterbankTest, TrianglesPeakNearOneAndSlaneyNormalisesArea) {
  MelOptions m;
  m.n_mels = 40;
  const MelFilterbank htk(m, 16000, 512);
  const auto dense = htk.Dense();
  for (int j = 2; j < 40; ++j) {  // low bands are narrower than one bin and may miss their peak
    float peak = 0;
    for (int k = 0; k < 257; ++k) peak = std::max(peak, dense[k * 40 + j]);
    EXPECT_GT(peak, 0.5f) << j;
    EXPECT_LE(peak, 1.0f) << j;
  }
  m.norm = "slaney";
  m.mel_scale = "slaney";
  const MelFilterbank sl(m, 16000, 512);
  const auto d2 = sl.Dense();
  // With area normalisation, sum_k w_k * bin_width ~ 1 for bands several bins wide.
  for (int j = 20; j < 40; ++j) {
    double area = 0;
    for (int k = 0; k < 257; ++k) area += d2[k * 40 + j] * (8000.0 / 256);
    EXPECT_NEAR(area, 1.0, 0.05) << j;
  }
}

TEST(MelFilterbankTest, ApplyEqualsDenseProduct) {
  MelOptions m;
  const MelFilterbank fb(m, 16000, 512);
  std::vector<float> spec(257);
  for (int k = 0; k < 257; ++k) spec[k] = static_cast<float>(1.0 + std::sin(0.1 * k));
  std::vector<float> out(64);
  fb.Apply(spec.data(), out.data());
  const auto dense = fb.Dense();
  for (int j = 0; j < 64; ++j) {
    double ref = 0;
    for (int k = 0; k < 257; ++k) ref += spec[k] * dense[k * 64 + j];
    EXPECT_NEAR(out[j], ref, 1e-4 * std::max(1.0, ref)) << j;
  }
}

}  // namespace
}  // namespace skyear
