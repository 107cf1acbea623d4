// ROC, AUC and standardised partial AUC (see metrics.h).
#include "calibrate/metrics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "core/error.h"

namespace skyear {
namespace {

double TrapezoidArea(const std::vector<double>& x, const std::vector<double>& y) {
  double area = 0;
  for (size_t i = 1; i < x.size(); ++i) area += (x[i] - x[i - 1]) * (y[i] + y[i - 1]) / 2.0;
  return area;
}

}  // namespace

RocCurve ComputeRoc(const std::vector<double>& scores, const std::vector<int>& labels) {
  if (scores.size() != labels.size())
    throw InputError("ROC: " + std::to_string(scores.size()) + " scores but " + std::to_string(labels.size()) + " labels");
  size_t positives = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (!std::isfinite(scores[i])) throw InputError("ROC: score " + std::to_string(i) + " is not finite");
    if (labels[i] != 0 && labels[i] != 1) throw InputError("ROC: label " + std::to_string(i) + " is not 0 or 1");
    positives += labels[i];
  }
  const size_t negatives = scores.size() - positives;
  if (positives == 0 || negatives == 0)
    throw InputError("ROC: needs both classes, got " + std::to_string(positives) + " positive and " +
                     std::to_string(negatives) + " negative scores");
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores[a] > scores[b]; });
  RocCurve roc;
  roc.fpr.push_back(0.0);
  roc.tpr.push_back(0.0);
  roc.thresholds.push_back(INFINITY);
  size_t tp = 0, fp = 0;
  for (size_t i = 0; i < order.size(); ++i) {
    (labels[order[i]] ? tp : fp) += 1;
    if (i + 1 < order.size() && scores[order[i + 1]] == scores[order[i]]) continue;  // ties form one point
    roc.fpr.push_back(static_cast<double>(fp) / negatives);
    roc.tpr.push_back(static_cast<double>(tp) / positives);
    roc.thresholds.push_back(scores[order[i]]);
  }
  return roc;
}

double RocAuc(const std::vector<double>& scores, const std::vector<int>& labels) {
  const RocCurve roc = ComputeRoc(scores, labels);
  return TrapezoidArea(roc.fpr, roc.tpr);
}

double PartialRocAuc(const std::vector<double>& scores, const std::vector<int>& labels, double max_fpr) {
  if (!(max_fpr > 0 && max_fpr <= 1)) throw InputError("pAUC: max_fpr must be in (0, 1], got " + std::to_string(max_fpr));
  const RocCurve roc = ComputeRoc(scores, labels);
  if (max_fpr == 1.0) return TrapezoidArea(roc.fpr, roc.tpr);
  // As scikit-learn: keep the points with fpr <= max_fpr and close the curve at max_fpr by
  // linear interpolation towards the next point.
  const size_t stop = static_cast<size_t>(std::upper_bound(roc.fpr.begin(), roc.fpr.end(), max_fpr) - roc.fpr.begin());
  std::vector<double> x(roc.fpr.begin(), roc.fpr.begin() + stop), y(roc.tpr.begin(), roc.tpr.begin() + stop);
  const double x0 = roc.fpr[stop - 1], x1 = roc.fpr[stop], y0 = roc.tpr[stop - 1], y1 = roc.tpr[stop];
  x.push_back(max_fpr);
  y.push_back(x1 == x0 ? y1 : y0 + (y1 - y0) * (max_fpr - x0) / (x1 - x0));
  const double partial = TrapezoidArea(x, y);
  const double min_area = 0.5 * max_fpr * max_fpr, max_area = max_fpr;
  return 0.5 * (1.0 + (partial - min_area) / (max_area - min_area));
}

}  // namespace skyear
