// The gamma distribution of DCASE-style thresholds: a maximum-likelihood fit (location 0)
// to victim-free scores and its quantile. Torch-free.
#pragma once

#include <vector>

namespace skyear {

struct GammaFit {
  double shape = 1.0;  // k
  double scale = 1.0;  // theta
};

// Maximum-likelihood shape and scale with location fixed at 0 (Newton on the shape
// equation log k - digamma(k) = log(mean) - mean(log x)). Throws InputError for fewer than
// two values, a value <= 0, or values that are all equal.
GammaFit FitGamma(const std::vector<double>& values);

// Regularised lower incomplete gamma P(k, x / theta): the CDF.
double GammaCdf(const GammaFit& fit, double x);

// The q-quantile (0 < q < 1) by bisection on the CDF.
double GammaQuantile(const GammaFit& fit, double q);

}  // namespace skyear
