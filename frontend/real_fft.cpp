// Real FFT via a half-size complex FFT (see real_fft.h).
#include "frontend/real_fft.h"

#include <fftw3.h>

#include <cmath>
#include <mutex>
#include <string>

#include "core/error.h"

namespace skyear {

namespace {
std::mutex g_fftw_planner_mutex;  // FFTW's planner is not thread-safe; execution is.
}

struct RealFft::Plan {
  fftwf_plan plan = nullptr;
};

void RealFft::FreeAligned::operator()(void* p) const { fftwf_free(p); }

RealFft::AlignedBuffer RealFft::Allocate(size_t floats) { return AlignedBuffer(fftwf_alloc_real(floats)); }

RealFft::RealFft(int n) : n_(n), plan_(std::make_unique<Plan>()) {
  if (n < 2 || n % 2 != 0) throw Error("RealFft: size must be even and >= 2, got " + std::to_string(n));
  const int m = n / 2;
  twiddle_.resize(m + 1);
  for (int k = 0; k <= m; ++k) {
    const double a = -2.0 * M_PI * k / n;
    twiddle_[k] = {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a))};
  }
  AlignedBuffer in = Allocate(n), out = Allocate(n);
  std::lock_guard<std::mutex> lock(g_fftw_planner_mutex);
  plan_->plan = fftwf_plan_dft_1d(m, reinterpret_cast<fftwf_complex*>(in.get()),
                                  reinterpret_cast<fftwf_complex*>(out.get()), FFTW_FORWARD, FFTW_ESTIMATE);
  if (!plan_->plan) throw Error("FFTW: cannot plan a complex FFT of size " + std::to_string(m));
}

RealFft::~RealFft() {
  if (plan_->plan) {
    std::lock_guard<std::mutex> lock(g_fftw_planner_mutex);
    fftwf_destroy_plan(plan_->plan);
  }
}

void RealFft::Forward(const float* in, std::complex<float>* scratch, std::complex<float>* out) const {
  const int m = n_ / 2;
  // z[t] = in[2t] + i in[2t+1]: the real array read as m interleaved complex values.
  fftwf_execute_dft(plan_->plan, reinterpret_cast<fftwf_complex*>(const_cast<float*>(in)),
                    reinterpret_cast<fftwf_complex*>(scratch));
  const float* z = reinterpret_cast<const float*>(scratch);  // interleaved re, im
  float* x = reinterpret_cast<float*>(out);
  const float* w = reinterpret_cast<const float*>(twiddle_.data());
  // X[0] and X[m] from z[0] alone (the even/odd parts are real there).
  x[0] = z[0] + z[1];
  x[1] = 0.0f;
  x[2 * m] = z[0] - z[1];
  x[2 * m + 1] = 0.0f;
  // 0 < k < m: E = (z[k] + conj(z[m-k])) / 2, O = (z[k] - conj(z[m-k])) / 2i, X[k] = E + W^k O.
  for (int k = 1; k < m; ++k) {
    const float ar = z[2 * k], ai = z[2 * k + 1];
    const float br = z[2 * (m - k)], bi = -z[2 * (m - k) + 1];
    const float er = 0.5f * (ar + br), ei = 0.5f * (ai + bi);
    const float orr = 0.5f * (ai - bi), oi = -0.5f * (ar - br);
    const float wr = w[2 * k], wi = w[2 * k + 1];
    x[2 * k] = er + wr * orr - wi * oi;
    x[2 * k + 1] = ei + wr * oi + wi * orr;
  }
}

}  // namespace skyear
