// Gamma fit and quantile (see gamma_fit.h). Special functions follow the standard series
// and continued-fraction expansions of the incomplete gamma function.
#include "calibrate/gamma_fit.h"

#include <cmath>
#include <string>

#include "core/error.h"

namespace skyear {
namespace {

// Digamma and trigamma: recurrence up to x >= 6, then the asymptotic series.
double Digamma(double x) {
  double result = 0;
  while (x < 6) {
    result -= 1 / x;
    x += 1;
  }
  const double f = 1 / (x * x);
  return result + std::log(x) - 0.5 / x - f * (1.0 / 12 - f * (1.0 / 120 - f * (1.0 / 252 - f * (1.0 / 240 - f / 132))));
}

double Trigamma(double x) {
  double result = 0;
  while (x < 6) {
    result += 1 / (x * x);
    x += 1;
  }
  const double f = 1 / (x * x);
  return result + 1 / x + f / 2 + (1 / (x * x * x)) * (1.0 / 6 - f * (1.0 / 30 - f * (1.0 / 42 - f / 30)));
}

double LowerRegularisedGamma(double a, double x) {
  if (x <= 0) return 0.0;
  const double log_prefix = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1) {  // series
    double term = 1 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::fabs(term) < std::fabs(sum) * 1e-16) break;
    }
    return sum * std::exp(log_prefix);
  }
  // Continued fraction for the upper part (modified Lentz).
  const double tiny = 1e-300;
  double b = x + 1 - a, c = 1 / tiny, d = 1 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::fabs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1) < 1e-16) break;
  }
  return 1.0 - std::exp(log_prefix) * h;
}

}  // namespace

GammaFit FitGamma(const std::vector<double>& values) {
  if (values.size() < 2) throw InputError("gamma fit: needs at least 2 scores, got " + std::to_string(values.size()));
  double sum = 0, sum_log = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!(values[i] > 0) || !std::isfinite(values[i]))
      throw InputError("gamma fit: scores must be finite and > 0, score " + std::to_string(i) + " is " +
                       std::to_string(values[i]));
    sum += values[i];
    sum_log += std::log(values[i]);
  }
  const double mean = sum / values.size();
  const double s = std::log(mean) - sum_log / values.size();
  if (!(s > 1e-12)) throw InputError("gamma fit: all scores are equal; no spread to fit");
  // Minka's closed-form start, then Newton on log k - digamma(k) - s = 0.
  double k = (3 - s + std::sqrt((s - 3) * (s - 3) + 24 * s)) / (12 * s);
  for (int it = 0; it < 100; ++it) {
    const double step = (std::log(k) - Digamma(k) - s) / (1 / k - Trigamma(k));
    double next = k - step;
    if (!(next > 0)) next = k / 2;
    const bool done = std::fabs(next - k) < 1e-12 * k;
    k = next;
    if (done) break;
  }
  return GammaFit{k, mean / k};
}

double GammaCdf(const GammaFit& fit, double x) { return LowerRegularisedGamma(fit.shape, x / fit.scale); }

double GammaQuantile(const GammaFit& fit, double q) {
  if (!(q > 0 && q < 1)) throw InputError("gamma quantile: q must be in (0, 1), got " + std::to_string(q));
  double lo = 0, hi = fit.shape * fit.scale;
  while (GammaCdf(fit, hi) < q) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-14 * hi; ++i) {
    const double mid = (lo + hi) / 2;
    (GammaCdf(fit, mid) < q ? lo : hi) = mid;
  }
  return (lo + hi) / 2;
}

}  // namespace skyear
