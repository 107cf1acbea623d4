// Real-input FFT of even size N and its inverse, through FFTW's real-data transforms
// (fftwf_plan_dft_r2c_1d / fftwf_plan_dft_c2r_1d). Planned with FFTW_ESTIMATE, so the
// algorithm, and every output bit, is the same in every run. Thread-safe after construction:
// planning and plan destruction hold one process-wide lock (FFTW's planner is not
// thread-safe; execution is). Buffers are the caller's.
//
// Speed, measured on the dev machine (FFTW 3.3.10 float, AVX-512 CPU, -march=native, best of
// runs on a shared 2-core box): FFTW's r2c for these sizes is itself a half-size complex FFT
// plus a radix-2 post-processing codelet, and that codelet is an SSE2 one whatever the
// planner flags (FFTW_MEASURE picks the same). So r2c is SLOWER than what this class did
// before (FFTW's half-size complex FFT plus our own even/odd pass, vectorised by the
// compiler), though not the 2x an earlier comment claimed (that compared r2c with the
// half-size complex FFT alone, 0.20 us): at N = 512 0.30-0.44 us against 0.25-0.36 us
// (1.2-1.4x), and the log-Mel clip (97 frames of 512) went from ~40 to ~46 us; at N = 24576
// 26.6 against 24.5 us. The inverse gained: c2r plus a copy of its input beat the former
// Hartley trick through the forward transform (0.31 against 0.60 us at 512, 36.8 against
// 39.5 us at 24576), so GCC-PHAT as a whole came out even. r2c/c2r buy one FFTW path, no
// twiddle table and no scratch buffer.
//
// Alignment: the plans are made on FFTW-allocated arrays and use SIMD codelets, so every
// array passed in must be 16-byte aligned (fftwf_alignment_of() == 0), as RealFft::Allocate,
// std::vector storage and operator new memory are on x86-64 and AArch64 (an array 8 bytes off
// crashes FFTW). A misaligned array throws Error.
#pragma once

#include <complex>
#include <memory>
#include <vector>

namespace skyear {

class RealFft {
 public:
  explicit RealFft(int n);
  ~RealFft();
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;

  int size() const { return n_; }
  int num_bins() const { return n_ / 2 + 1; }

  // in: n real values (left unchanged). out: n/2 + 1 bins X[k] = sum_t in[t] e^{-2 pi i k t / n}
  // (the imaginary parts of X[0] and X[n/2] are 0). Both 16-byte aligned, not overlapping.
  void Forward(const float* in, std::complex<float>* out) const;

  // Allocates 16-byte aligned float storage (FFTW's allocator).
  struct FreeAligned {
    void operator()(void* p) const;
  };
  using AlignedBuffer = std::unique_ptr<float, FreeAligned>;
  static AlignedBuffer Allocate(size_t floats);

 private:
  int n_;
  struct Plan;
  std::unique_ptr<Plan> plan_;
};

// The inverse of RealFft, unnormalised: a Hermitian spectrum to n real values.
class InverseRealFft {
 public:
  explicit InverseRealFft(int n);
  ~InverseRealFft();
  InverseRealFft(const InverseRealFft&) = delete;
  InverseRealFft& operator=(const InverseRealFft&) = delete;

  int size() const { return n_; }
  int num_bins() const { return n_ / 2 + 1; }

  // in: n/2 + 1 bins H[k] of a spectrum with H[n-k] = conj(H[k]). out: n values
  // x[t] = sum_{k=0}^{n-1} H[k] e^{+2 pi i k t / n} (no 1/n), i.e. n times the inverse DFT.
  // The imaginary parts of H[0] and H[n/2] are ignored. FFTW's c2r uses `in` as workspace:
  // its contents are DESTROYED. Both 16-byte aligned, not overlapping.
  void Backward(std::complex<float>* in, float* out) const;

 private:
  int n_;
  struct Plan;
  std::unique_ptr<Plan> plan_;
};

}  // namespace skyear
