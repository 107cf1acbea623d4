// Tests for frontend/mel_filterbank: scales invert; with norm none each triangle is 1 at a
// centre that falls on a bin and linear on its flanks (closed form), and adjacent triangles
// sum to 1 between their centres; Slaney normalisation gives unit area.
#include "frontend/mel_filterbank.h"

#include <gtest/gtest.h>

#include <algorithm>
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

TEST(MelFilterbankTest, HtkTrianglesOnBinCentresPeakAtExactlyOne) {
  // HTK mel is 2595 log10(1 + f / 700). From f_min = 0 to f_max = 700 (1.5^7 - 1) Hz, 6 mels
  // put the 8 edge and centre points (equally spaced in mel) at f_i = 700 (1.5^i - 1) Hz:
  // 0, 350, 875, 1662.5, 2843.75, 4615.625, 7273.4375 and 11260.16 Hz. At 44800 Hz with a
  // 4096-point FFT a bin is 700 / 64 Hz wide, so the centres i = 1..6 sit on bins
  // 64 (1.5^i - 1) = 32, 80, 152, 260, 422 and 665, where each triangle (norm none) is 1;
  // elsewhere it is the straight line from its lower edge to its centre and on to its upper
  // edge. All computed here in closed form, not through the mel scale.
  MelOptions m;
  m.n_mels = 6;
  m.f_max = 700.0 * (std::pow(1.5, 7) - 1.0);
  const int rate = 44800, n_fft = 4096, bins = n_fft / 2 + 1;
  const MelFilterbank fb(m, rate, n_fft);
  ASSERT_EQ(fb.num_mels(), 6);
  ASSERT_EQ(fb.num_bins(), bins);
  const auto dense = fb.Dense();
  const double bin_hz = static_cast<double>(rate) / n_fft;
  auto edge = [](int i) { return 700.0 * (std::pow(1.5, i) - 1.0); };
  const int centre_bins[6] = {32, 80, 152, 260, 422, 665};
  for (int j = 0; j < 6; ++j) {
    const double lo = edge(j), centre = edge(j + 1), hi = edge(j + 2);
    ASSERT_EQ(centre / bin_hz, centre_bins[j]) << "premise: the centre is on a bin";
    EXPECT_NEAR(dense[centre_bins[j] * 6 + j], 1.0, 1e-6) << "filter " << j;
    int peak_bin = 0;
    for (int k = 0; k < bins; ++k) {
      const double f = k * bin_hz;
      const double want = std::max(0.0, std::min((f - lo) / (centre - lo), (hi - f) / (hi - centre)));
      EXPECT_NEAR(dense[k * 6 + j], want, 2e-6) << "filter " << j << " bin " << k;
      if (dense[k * 6 + j] > dense[peak_bin * 6 + j]) peak_bin = k;
    }
    EXPECT_EQ(peak_bin, centre_bins[j]) << "filter " << j;
  }
}

TEST(MelFilterbankTest, AdjacentFiltersSumToOneBetweenCentres) {
  // With norm none, between the centres c_j and c_j+1 only filters j and j+1 are non-zero,
  // the one falling as the other rises: they sum to 1. Outside [c_1, c_n] the sum is below
  // 1 (one triangle's outer flank alone), and 0 beyond the edges.
  for (const char* scale : {"htk", "slaney"})
    for (int n_mels : {40, 64}) {
      MelOptions m;
      m.n_mels = n_mels;
      m.f_min = 50.0;
      m.mel_scale = scale;
      const MelFilterbank fb(m, 16000, 512);
      const auto dense = fb.Dense();
      const double m_lo = HzToMel(m.f_min, scale), m_hi = HzToMel(8000.0, scale);
      auto point = [&](int i) { return MelToHz(m_lo + (m_hi - m_lo) * i / (n_mels + 1), scale); };
      const double first_centre = point(1), last_centre = point(n_mels);
      int inside = 0;
      for (int k = 0; k < 257; ++k) {
        const double f = k * 16000.0 / 512;
        double sum = 0;
        for (int j = 0; j < n_mels; ++j) sum += dense[k * n_mels + j];
        if (f > first_centre + 0.01 && f < last_centre - 0.01) {
          ++inside;
          EXPECT_NEAR(sum, 1.0, 1e-6) << scale << " " << n_mels << " mels, bin " << k;
        } else {
          EXPECT_LT(sum, 1.0 + 1e-6) << scale << " " << n_mels << " mels, bin " << k;
          if (f <= m.f_min || f >= 8000.0) EXPECT_EQ(sum, 0.0) << scale << " bin " << k;
        }
      }
      EXPECT_GT(inside, 200) << "premise: most bins lie between the first and the last centre";
    }
}

TEST(MelFilterbankTest, SlaneyNormalisesArea) {
  MelOptions m;
  m.n_mels = 40;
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
