// Real-input FFT of even size N through FFTW's complex FFT of size N/2 and one
// post-processing pass (the even/odd split). FFTW's own r2c transform runs about 2x slower
// here than its complex codelets, and the STFT spends most of its time in this FFT.
// Planned with FFTW_ESTIMATE, so the algorithm, and every output bit, is the same in every
// run. Thread-safe after construction; buffers are the caller's.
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

  // in: n real values, 16-byte aligned (AlignedBuffer). scratch: n/2 complex values,
  // 16-byte aligned. out: n/2 + 1 bins X[k] = sum_t in[t] e^{-2 pi i k t / n}.
  void Forward(const float* in, std::complex<float>* scratch, std::complex<float>* out) const;

  // Allocates 16-byte aligned float storage (FFTW's allocator).
  struct FreeAligned {
    void operator()(void* p) const;
  };
  using AlignedBuffer = std::unique_ptr<float, FreeAligned>;
  static AlignedBuffer Allocate(size_t floats);

 private:
  int n_;
  std::vector<std::complex<float>> twiddle_;  // e^{-2 pi i k / n}, k = 0..n/2
  struct Plan;
  std::unique_ptr<Plan> plan_;
};

}  // namespace skyear
