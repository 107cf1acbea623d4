// Tests for frontend/real_fft: the forward and inverse transforms equal a double-precision
// DFT for several even sizes; the forward keeps its input; misaligned arrays are refused.
#include "frontend/real_fft.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace {

TEST(RealFftTest, MatchesDirectDft) {
  Rng rng(8);
  for (int n : {2, 4, 6, 400, 512, 1024}) {
    const RealFft fft(n);
    ASSERT_EQ(fft.num_bins(), n / 2 + 1);
    auto in = RealFft::Allocate(n);
    std::vector<std::complex<float>> out(n / 2 + 1);
    for (int i = 0; i < n; ++i) in.get()[i] = static_cast<float>(rng.Normal());
    fft.Forward(in.get(), out.data());
    double scale = 0;
    for (int i = 0; i < n; ++i) scale += std::fabs(in.get()[i]);
    for (int k = 0; k <= n / 2; ++k) {
      std::complex<double> ref = 0;
      for (int t = 0; t < n; ++t) ref += static_cast<double>(in.get()[t]) * std::polar(1.0, -2 * M_PI * k * t / n);
      // float32 round-off relative to the input's L1 norm
      EXPECT_NEAR(out[k].real(), ref.real(), 1e-6 * scale) << "n " << n << " k " << k;
      EXPECT_NEAR(out[k].imag(), ref.imag(), 1e-6 * scale) << "n " << n << " k " << k;
    }
  }
}

TEST(RealFftTest, ForwardKeepsItsInput) {
  const int n = 512;
  const RealFft fft(n);
  auto in = RealFft::Allocate(n);
  for (int i = 0; i < n; ++i) in.get()[i] = static_cast<float>(i % 7) - 3.0f;
  const std::vector<float> copy(in.get(), in.get() + n);
  std::vector<std::complex<float>> out(n / 2 + 1);
  fft.Forward(in.get(), out.data());
  EXPECT_EQ(std::vector<float>(in.get(), in.get() + n), copy);
}

TEST(RealFftTest, InverseMatchesDirectDft) {
  Rng rng(9);
  for (int n : {2, 4, 6, 400, 512, 1024}) {
    const InverseRealFft ifft(n);
    ASSERT_EQ(ifft.num_bins(), n / 2 + 1);
    const int bins = n / 2 + 1;
    std::vector<std::complex<float>> spectrum(bins);
    for (int k = 0; k < bins; ++k)  // Hermitian: DC and Nyquist are real
      spectrum[k] = {static_cast<float>(rng.Normal()), k == 0 || k == n / 2 ? 0.0f : static_cast<float>(rng.Normal())};
    std::vector<std::complex<float>> in = spectrum;  // Backward destroys its input
    std::vector<float> out(n);
    ifft.Backward(in.data(), out.data());
    double scale = 0;
    for (const auto& c : spectrum) scale += 2 * (std::fabs(c.real()) + std::fabs(c.imag()));
    for (int t = 0; t < n; ++t) {
      double ref = spectrum[0].real();
      for (int k = 1; k < n / 2; ++k) ref += 2 * std::real(std::complex<double>(spectrum[k]) * std::polar(1.0, 2 * M_PI * k * t / n));
      ref += spectrum[n / 2].real() * (t % 2 == 0 ? 1.0 : -1.0);
      EXPECT_NEAR(out[t], ref, 1e-6 * scale) << "n " << n << " t " << t;
    }
  }
}

TEST(RealFftTest, MisalignedArraysAreRefused) {
  const RealFft fft(8);
  auto in = RealFft::Allocate(16);
  std::vector<std::complex<float>> out(5);
  EXPECT_THROW(fft.Forward(in.get() + 1, out.data()), Error);
}

TEST(RealFftTest, OddSizeIsRejected) {
  EXPECT_THROW(RealFft(511), Error);
  EXPECT_THROW(InverseRealFft(511), Error);
}

}  // namespace
}  // namespace skyear
