// Tests for calibrate/metrics: ROC AUC and McClish-standardised pAUC equal scikit-learn's
// roc_auc_score (with and without max_fpr) on the committed fixture
// (tests/fixtures/metrics/README.md), and the definitions hold on hand-made cases: exactly 1
// for separable sets, 0 for swapped labels, 0.5 for identical score sets, the Mann-Whitney
// pair count on a random one.
#include "calibrate/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

nlohmann::json Fixture() {
  return nlohmann::json::parse(ReadTextFile(test::SourceDir() / "tests" / "fixtures" / "metrics" / "metrics_cases.json"));
}

TEST(MetricsTest, AucAndPartialAucEqualScikitLearn) {
  const auto fixture = Fixture();
  ASSERT_GE(fixture["roc"].size(), 6u);
  for (const auto& c : fixture["roc"]) {
    const auto scores = c["scores"].get<std::vector<double>>();
    const auto labels = c["labels"].get<std::vector<int>>();
    EXPECT_NEAR(RocAuc(scores, labels), c["auc"].get<double>(), 1e-12);
    for (auto it = c["pauc"].begin(); it != c["pauc"].end(); ++it)
      EXPECT_NEAR(PartialRocAuc(scores, labels, std::stod(it.key())), it.value().get<double>(), 1e-12)
          << "max_fpr " << it.key() << " (" << fixture["provenance"] << ")";
  }
}

TEST(MetricsTest, PerfectChanceAndInvertedScores) {
  const std::vector<int> labels = {1, 1, 1, 0, 0, 0};
  EXPECT_DOUBLE_EQ(RocAuc({6, 5, 4, 3, 2, 1}, labels), 1.0);
  EXPECT_DOUBLE_EQ(PartialRocAuc({6, 5, 4, 3, 2, 1}, labels, 0.1), 1.0);
  EXPECT_DOUBLE_EQ(RocAuc({1, 1, 1, 1, 1, 1}, labels), 0.5);  // all tied: the diagonal
  EXPECT_DOUBLE_EQ(PartialRocAuc({1, 1, 1, 1, 1, 1}, labels, 0.1), 0.5);
  EXPECT_DOUBLE_EQ(RocAuc({1, 2, 3, 4, 5, 6}, labels), 0.0);
  EXPECT_DOUBLE_EQ(PartialRocAuc({6, 5, 4, 3, 2, 1}, labels, 1.0), 1.0);
}

TEST(MetricsTest, SeparableSwappedAndIdenticalSetsOfUnequalSize) {
  // 7 positives above 11 negatives, shuffled together so that order in the input carries no
  // information: a perfectly separable set.
  const std::vector<double> pos = {0.91, 3.5, 1.2, 2.0, 7.0, 1.01, 4.4};
  const std::vector<double> neg = {0.1, 0.9, -2.0, 0.5, 0.3, 0.0, 0.75, -0.4, 0.2, 0.89, 0.6};
  std::vector<double> scores;
  std::vector<int> labels;
  for (size_t i = 0; i < neg.size(); ++i) {
    scores.push_back(neg[i]), labels.push_back(0);
    if (i < pos.size()) scores.push_back(pos[i]), labels.push_back(1);
  }
  EXPECT_EQ(RocAuc(scores, labels), 1.0);
  for (double max_fpr : {0.05, 0.1, 0.5}) EXPECT_EQ(PartialRocAuc(scores, labels, max_fpr), 1.0) << max_fpr;
  // Swapped labels: every positive below every negative.
  std::vector<int> swapped(labels.size());
  for (size_t i = 0; i < labels.size(); ++i) swapped[i] = 1 - labels[i];
  EXPECT_EQ(RocAuc(scores, swapped), 0.0);
  // McClish's minimum: no area at all below max_fpr standardises to 0.5 * (1 - (f^2/2) / (f - f^2/2)).
  EXPECT_NEAR(PartialRocAuc(scores, swapped, 0.1), 0.5 * (1 - 0.005 / 0.095), 1e-12);
  // The same set of scores in both classes (not all tied): every positive-negative pair is a
  // win, a loss or a tie as often as its mirror, so the AUC is exactly one half.
  std::vector<double> same;
  std::vector<int> same_labels;
  for (double s : pos) same.insert(same.end(), {s, s}), same_labels.insert(same_labels.end(), {1, 0});
  EXPECT_DOUBLE_EQ(RocAuc(same, same_labels), 0.5);
}

TEST(MetricsTest, AucIsTheFractionOfCorrectlyOrderedPairs) {
  // Mann-Whitney: AUC = P(positive > negative) + P(tie) / 2, counted over all pairs, here on
  // 60 + 90 scores rounded to 0.1 so that ties occur.
  std::vector<double> scores;
  std::vector<int> labels;
  uint64_t state = 12345;
  auto next = [&] { return (state = state * 6364136223846793005ULL + 1442695040888963407ULL) >> 33; };
  for (int i = 0; i < 150; ++i) {
    labels.push_back(i < 60 ? 1 : 0);
    scores.push_back(std::round((static_cast<double>(next() % 1000) / 100.0 + (i < 60 ? 1.5 : 0.0)) * 10) / 10);
  }
  double wins = 0;
  for (size_t i = 0; i < scores.size(); ++i)
    for (size_t j = 0; j < scores.size(); ++j)
      if (labels[i] == 1 && labels[j] == 0) wins += scores[i] > scores[j] ? 1.0 : scores[i] == scores[j] ? 0.5 : 0.0;
  const double expected = wins / (60.0 * 90.0);
  ASSERT_GT(expected, 0.55) << "premise: a set neither separable nor chance";
  ASSERT_LT(expected, 0.95);
  EXPECT_NEAR(RocAuc(scores, labels), expected, 1e-12);
}

TEST(MetricsTest, RocCurveHasOnePointPerDistinctScore) {
  const RocCurve roc = ComputeRoc({0.9, 0.8, 0.8, 0.1}, {1, 0, 1, 0});
  ASSERT_EQ(roc.fpr.size(), 4u);  // (0,0), >=0.9, >=0.8, >=0.1
  EXPECT_DOUBLE_EQ(roc.tpr[1], 0.5);
  EXPECT_DOUBLE_EQ(roc.fpr[2], 0.5);
  EXPECT_DOUBLE_EQ(roc.tpr[2], 1.0);
  EXPECT_DOUBLE_EQ(roc.fpr[3], 1.0);
}

TEST(MetricsTest, UndefinedCasesThrow) {
  EXPECT_THROW(RocAuc({1, 2}, {1, 1}), InputError);
  EXPECT_THROW(RocAuc({1, 2}, {0, 1, 1}), InputError);
  EXPECT_THROW(RocAuc({1, NAN}, {0, 1}), InputError);
  EXPECT_THROW(PartialRocAuc({1, 2}, {0, 1}, 0.0), InputError);
}

}  // namespace
}  // namespace skyear
