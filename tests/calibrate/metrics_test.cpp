// Tests for calibrate/metrics: ROC AUC and McClish-standardised pAUC equal scikit-learn's
// roc_auc_score (with and without max_fpr) on the committed fixture
// (tests/fixtures/metrics/README.md), and the definitions hold on hand-made cases.
#include "calibrate/metrics.h"

#include <gtest/gtest.h>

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
