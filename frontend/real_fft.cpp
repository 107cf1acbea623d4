// Real FFT and its inverse through FFTW's r2c / c2r transforms (see real_fft.h).
#include "frontend/real_fft.h"

#include <fftw3.h>

#include <mutex>
#include <string>

#include "core/error.h"

namespace skyear {

namespace {

std::mutex g_fftw_planner_mutex;  // FFTW's planner is not thread-safe; execution is.

// The plans are made on FFTW-allocated (aligned) arrays; FFTW's new-array execute
// functions require arrays with the same alignment.
void CheckAligned(const void* in, const void* out, const char* where) {
  if (fftwf_alignment_of(static_cast<float*>(const_cast<void*>(in))) != 0 ||
      fftwf_alignment_of(static_cast<float*>(const_cast<void*>(out))) != 0)
    throw Error(std::string(where) + ": arrays must be 16-byte aligned (RealFft::Allocate)");
}

void CheckSize(int n, const char* who) {
  if (n < 2 || n % 2 != 0) throw Error(std::string(who) + ": size must be even and >= 2, got " + std::to_string(n));
}

void DestroyPlan(fftwf_plan plan) {
  if (!plan) return;
  std::lock_guard<std::mutex> lock(g_fftw_planner_mutex);
  fftwf_destroy_plan(plan);
}

}  // namespace

struct RealFft::Plan {
  fftwf_plan plan = nullptr;
};

struct InverseRealFft::Plan {
  fftwf_plan plan = nullptr;
};

void RealFft::FreeAligned::operator()(void* p) const { fftwf_free(p); }

RealFft::AlignedBuffer RealFft::Allocate(size_t floats) { return AlignedBuffer(fftwf_alloc_real(floats)); }

RealFft::RealFft(int n) : n_(n), plan_(std::make_unique<Plan>()) {
  CheckSize(n, "RealFft");
  // FFTW_ESTIMATE never touches the arrays while planning; r2c preserves its input by default.
  AlignedBuffer in = Allocate(n), out = Allocate(n + 2);
  std::lock_guard<std::mutex> lock(g_fftw_planner_mutex);
  plan_->plan = fftwf_plan_dft_r2c_1d(n, in.get(), reinterpret_cast<fftwf_complex*>(out.get()), FFTW_ESTIMATE);
  if (!plan_->plan) throw Error("FFTW: cannot plan a real FFT of size " + std::to_string(n));
}

RealFft::~RealFft() { DestroyPlan(plan_->plan); }

void RealFft::Forward(const float* in, std::complex<float>* out) const {
  CheckAligned(in, out, "RealFft::Forward");
  // fftwf_complex is float[2], layout-compatible with std::complex<float>. The r2c plan is
  // out-of-place and keeps its input (FFTW's default for r2c), so the const_cast is safe.
  fftwf_execute_dft_r2c(plan_->plan, const_cast<float*>(in), reinterpret_cast<fftwf_complex*>(out));
}

InverseRealFft::InverseRealFft(int n) : n_(n), plan_(std::make_unique<Plan>()) {
  CheckSize(n, "InverseRealFft");
  RealFft::AlignedBuffer in = RealFft::Allocate(n + 2), out = RealFft::Allocate(n);
  std::lock_guard<std::mutex> lock(g_fftw_planner_mutex);
  plan_->plan = fftwf_plan_dft_c2r_1d(n, reinterpret_cast<fftwf_complex*>(in.get()), out.get(), FFTW_ESTIMATE);
  if (!plan_->plan) throw Error("FFTW: cannot plan an inverse real FFT of size " + std::to_string(n));
}

InverseRealFft::~InverseRealFft() { DestroyPlan(plan_->plan); }

void InverseRealFft::Backward(std::complex<float>* in, float* out) const {
  CheckAligned(in, out, "InverseRealFft::Backward");
  fftwf_execute_dft_c2r(plan_->plan, reinterpret_cast<fftwf_complex*>(in), out);
}

}  // namespace skyear
