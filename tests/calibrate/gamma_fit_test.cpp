// Tests for calibrate/gamma_fit: the maximum-likelihood fit (location 0) and quantiles equal
// SciPy's gamma.fit(floc=0) and gamma.ppf on the committed fixture.
#include "calibrate/gamma_fit.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

TEST(GammaFitTest, MatchesScipyFitAndQuantiles) {
  const auto fixture =
      nlohmann::json::parse(ReadTextFile(test::SourceDir() / "tests" / "fixtures" / "metrics" / "metrics_cases.json"));
  for (const auto& g : fixture["gamma"]) {
    const GammaFit fit = FitGamma(g["values"].get<std::vector<double>>());
    // SciPy solves the same shape equation numerically; 1e-6 relative is well inside its tolerance.
    EXPECT_NEAR(fit.shape / g["shape"].get<double>(), 1.0, 1e-6);
    EXPECT_NEAR(fit.scale / g["scale"].get<double>(), 1.0, 1e-6);
    for (auto it = g["quantiles"].begin(); it != g["quantiles"].end(); ++it)
      EXPECT_NEAR(GammaQuantile(fit, std::stod(it.key())) / it.value().get<double>(), 1.0, 1e-6) << "q " << it.key();
  }
}

TEST(GammaFitTest, CdfOfQuantileRoundTrips) {
  const GammaFit fit{3.0, 0.5};
  for (double q : {0.01, 0.5, 0.9, 0.999}) EXPECT_NEAR(GammaCdf(fit, GammaQuantile(fit, q)), q, 1e-10);
  // Shape 1 is the exponential distribution: quantile -scale * log(1 - q).
  EXPECT_NEAR(GammaQuantile({1.0, 2.0}, 0.9), -2.0 * std::log(0.1), 1e-9);
}

TEST(GammaFitTest, BadInputThrows) {
  EXPECT_THROW(FitGamma({1.0}), InputError);
  EXPECT_THROW(FitGamma({1.0, 0.0, 2.0}), InputError);
  EXPECT_THROW(FitGamma({2.0, 2.0, 2.0}), InputError);
  EXPECT_THROW(GammaQuantile({1.0, 1.0}, 1.0), InputError);
}

}  // namespace
}  // namespace skyear
