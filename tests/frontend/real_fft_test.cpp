// Tests for frontend/real_fft: equals a double-precision DFT for several even sizes.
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
    auto scratch = RealFft::Allocate(n);
    std::vector<std::complex<float>> out(n / 2 + 1);
    for (int i = 0; i < n; ++i) in.get()[i] = static_cast<float>(rng.Normal());
    fft.Forward(in.get(), reinterpret_cast<std::complex<float>*>(scratch.get()), out.data());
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

TEST(RealFftTest, OddSizeIsRejected) { EXPECT_THROW(RealFft(511), Error); }

}  // namespace
}  // namespace skyear
