// Victim-free error statistics (see error_statistics.h).
#include "calibrate/error_statistics.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>

#include "core/error.h"

namespace skyear {

std::vector<double> LogErrors(const std::vector<double>& errors) {
  std::vector<double> out(errors.size());
  for (size_t i = 0; i < errors.size(); ++i) out[i] = std::log(std::max(errors[i], 1e-8));
  return out;
}

ErrorStatistics FitErrorStatistics(const std::vector<std::vector<double>>& vectors) {
  if (vectors.size() < 2)
    throw InputError("error statistics: expected at least 2 victim-free windows, got " + std::to_string(vectors.size()));
  const int p = static_cast<int>(vectors.front().size());
  const int64_t n = static_cast<int64_t>(vectors.size());
  if (p < 1) throw InputError("error statistics: empty error vectors");
  Eigen::MatrixXd X(n, p);
  for (int64_t i = 0; i < n; ++i) {
    if (static_cast<int>(vectors[i].size()) != p)
      throw InputError("error statistics: vector " + std::to_string(i) + " has " + std::to_string(vectors[i].size()) +
                       " values, the first has " + std::to_string(p));
    for (int j = 0; j < p; ++j) X(i, j) = vectors[i][j];
  }
  ErrorStatistics s;
  s.dims = p;
  s.windows = n;
  const Eigen::RowVectorXd mean = X.colwise().mean();
  X.rowwise() -= mean;
  Eigen::RowVectorXd sd = (X.array().square().colwise().sum() / static_cast<double>(n)).sqrt();
  // A component that never varies would divide by zero: give it a tiny floor relative to
  // the typical spread, so it counts like any other without dominating.
  const double typical = sd.mean() > 0 ? sd.mean() : 1.0;
  for (int j = 0; j < p; ++j) sd(j) = std::max(sd(j), 1e-6 * typical + 1e-12);
  const Eigen::MatrixXd Y = X.array().rowwise() / sd.array();  // standardised
  // Ledoit-Wolf towards mu I on the standardised data (sklearn's ledoit_wolf_shrinkage).
  const Eigen::MatrixXd S = (Y.transpose() * Y) / static_cast<double>(n);
  const double mu = S.trace() / p;
  const double delta = (S - mu * Eigen::MatrixXd::Identity(p, p)).squaredNorm() / p;
  const double s_norm2 = S.squaredNorm();
  double beta_sum = 0;
  for (int64_t i = 0; i < n; ++i) {
    const Eigen::VectorXd y = Y.row(i).transpose();
    const double yy = y.squaredNorm();
    beta_sum += yy * yy - 2.0 * y.dot(S * y) + s_norm2;  // ||y y^T - S||_F^2
  }
  const double beta = std::min(beta_sum / (static_cast<double>(n) * n) / p, delta);
  s.shrinkage = delta > 0 ? beta / delta : 1.0;
  const Eigen::MatrixXd shrunk = s.shrinkage * mu * Eigen::MatrixXd::Identity(p, p) + (1.0 - s.shrinkage) * S;
  const Eigen::MatrixXd inv_corr = shrunk.ldlt().solve(Eigen::MatrixXd::Identity(p, p));
  // Back to the units of x - center: P = D^-1 C^-1 D^-1.
  const Eigen::MatrixXd P = sd.transpose().cwiseInverse().asDiagonal() * inv_corr * sd.cwiseInverse().asDiagonal();
  s.center.assign(mean.data(), mean.data() + p);
  s.scale.assign(sd.data(), sd.data() + p);
  s.precision.resize(static_cast<size_t>(p) * p);
  for (int r = 0; r < p; ++r)
    for (int c = 0; c < p; ++c) s.precision[static_cast<size_t>(r) * p + c] = 0.5 * (P(r, c) + P(c, r));
  return s;
}

double ZScoreTopK(const std::vector<double>& x, const ErrorStatistics& s, int k) {
  std::vector<double> z(x.size());
  for (size_t j = 0; j < x.size(); ++j) z[j] = (x[j] - s.center[j]) / s.scale[j];
  k = std::clamp(k, 1, static_cast<int>(z.size()));
  std::partial_sort(z.begin(), z.begin() + k, z.end(), std::greater<double>());
  double sum = 0;
  for (int i = 0; i < k; ++i) sum += z[i];
  return sum / k;
}

double MahalanobisPerDim(const std::vector<double>& x, const ErrorStatistics& s) {
  const int p = s.dims;
  std::vector<double> d(p);
  for (int j = 0; j < p; ++j) d[j] = x[j] - s.center[j];
  double q = 0;
  for (int r = 0; r < p; ++r) {
    double row = 0;
    for (int c = 0; c < p; ++c) row += s.precision[static_cast<size_t>(r) * p + c] * d[c];
    q += d[r] * row;
  }
  return q / p;
}

nlohmann::json ErrorStatistics::ToJson() const {
  return {{"dims", dims},     {"windows", windows},   {"shrinkage", shrinkage}, {"space", "log error"},
          {"center", center}, {"scale", scale},       {"precision", precision}};
}

ErrorStatistics ErrorStatistics::FromJson(const nlohmann::json& j, const std::string& where) {
  ErrorStatistics s;
  try {
    s.dims = j.at("dims");
    s.windows = j.at("windows");
    s.shrinkage = j.at("shrinkage");
    s.center = j.at("center").get<std::vector<double>>();
    s.scale = j.at("scale").get<std::vector<double>>();
    s.precision = j.at("precision").get<std::vector<double>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": score_statistics: " + e.what());
  }
  const size_t p = static_cast<size_t>(std::max(0, s.dims));
  if (s.dims < 1 || s.center.size() != p || s.scale.size() != p || s.precision.size() != p * p)
    throw InputError(where + ": score_statistics: expected dims >= 1 with center and scale of dims values and precision of "
                     "dims x dims, got dims " + std::to_string(s.dims) + ", " + std::to_string(s.center.size()) + ", " +
                     std::to_string(s.scale.size()) + ", " + std::to_string(s.precision.size()));
  for (double v : s.scale)
    if (!(v > 0) || !std::isfinite(v)) throw InputError(where + ": score_statistics.scale: expected positive finite values");
  for (double v : s.precision)
    if (!std::isfinite(v)) throw InputError(where + ": score_statistics.precision: expected finite values");
  return s;
}

}  // namespace skyear
