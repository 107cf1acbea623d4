// Detection metrics that a threshold of zero cannot game: ROC AUC and the McClish-
// standardised partial AUC (exactly scikit-learn's roc_auc_score(max_fpr=...)), computed
// from scores and binary labels. Torch-free.
#pragma once

#include <vector>

namespace skyear {

// The ROC curve as scikit-learn's roc_curve (without dropping collinear points): one point
// per distinct score, thresholds descending, starting at (0, 0) for "nothing is positive".
// Point i counts a score as positive when score >= thresholds[i].
struct RocCurve {
  std::vector<double> fpr, tpr, thresholds;
};

// Throws InputError when either class is empty (the AUC is undefined then).
RocCurve ComputeRoc(const std::vector<double>& scores, const std::vector<int>& labels);

// Area under the whole ROC curve (trapezoidal; ties count half).
double RocAuc(const std::vector<double>& scores, const std::vector<int>& labels);

// Partial AUC up to max_fpr in (0, 1], standardised by McClish (1989) so that 0.5 is
// chance and 1 is perfect: 0.5 * (1 + (A - max_fpr^2 / 2) / (max_fpr - max_fpr^2 / 2)).
// max_fpr = 1 gives the plain AUC.
double PartialRocAuc(const std::vector<double>& scores, const std::vector<int>& labels, double max_fpr);

}  // namespace skyear
