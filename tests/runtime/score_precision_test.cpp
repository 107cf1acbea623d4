// Tests for runtime/score_precision: the choice at calibration and at load (a bf16 model on
// a CPU without bf16 falls back to fp32 and says why), and the scope: matrix products in
// bf16 inside it, fp64 left alone (the statistics' quadratic forms), the state before
// restored after it, nested or not.
#include "runtime/score_precision.h"

#include <ATen/autocast_mode.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/error.h"

namespace skyear {
namespace {

CpuFeatures WithBf16() {
  CpuFeatures f;
  f.avx512_bf16 = true;
  return f;
}

TEST(ScorePrecisionTest, CalibrationTakesBf16WhereTheCpuHasItUnlessAskedOtherwise) {
  EXPECT_EQ(ChoosePrecision("auto", WithBf16()).precision, ScorePrecision::kBf16);
  EXPECT_EQ(ChoosePrecision("auto", CpuFeatures{}).precision, ScorePrecision::kFp32);
  EXPECT_EQ(ChoosePrecision("fp32", WithBf16()).precision, ScorePrecision::kFp32);
  const PrecisionChoice emulated = ChoosePrecision("bf16", CpuFeatures{});
  EXPECT_EQ(emulated.precision, ScorePrecision::kBf16);
  EXPECT_NE(emulated.reason.find("emulated"), std::string::npos) << emulated.reason;
  EXPECT_NE(ChoosePrecision("auto", WithBf16()).reason.find("avx512_bf16"), std::string::npos);
  EXPECT_THROW(ChoosePrecision("fp16", WithBf16()), ConfigError);
}

TEST(ScorePrecisionTest, RuntimeScoresAsCalibratedAndFallsBackToFp32WithoutBf16) {
  EXPECT_EQ(ChooseRuntimePrecision(ScorePrecision::kFp32, WithBf16()).precision, ScorePrecision::kFp32);
  const PrecisionChoice same = ChooseRuntimePrecision(ScorePrecision::kBf16, WithBf16());
  EXPECT_EQ(same.precision, ScorePrecision::kBf16);
  EXPECT_FALSE(same.fallback);
  CpuFeatures hidden;
  hidden.bf16_hidden_by_environment = true;
  const PrecisionChoice fallback = ChooseRuntimePrecision(ScorePrecision::kBf16, hidden);
  EXPECT_EQ(fallback.precision, ScorePrecision::kFp32);
  EXPECT_TRUE(fallback.fallback);
  EXPECT_NE(fallback.reason.find("calibrated in bf16"), std::string::npos) << fallback.reason;
  EXPECT_NE(fallback.reason.find("SKYEAR_CPU_BF16=0"), std::string::npos) << fallback.reason;
}

TEST(ScorePrecisionTest, ParsingNamesTheSourceOfABadValue) {
  EXPECT_EQ(ParseScorePrecision("bf16", "m.pt"), ScorePrecision::kBf16);
  EXPECT_EQ(ParseScorePrecision("fp32", "m.pt"), ScorePrecision::kFp32);
  try {
    ParseScorePrecision("half", "m.pt");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("m.pt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'half'"), std::string::npos) << e.what();
  }
}

TEST(ScorePrecisionTest, ScopeRunsMatrixProductsInBf16AndLeavesFp64AndTheStateAfter) {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({4, 8}), w = torch::randn({3, 8});
  ASSERT_FALSE(at::autocast::is_cpu_enabled());
  {
    PrecisionScope fp32(ScorePrecision::kFp32);
    EXPECT_EQ(torch::linear(x, w).scalar_type(), torch::kFloat32);
  }
  {
    PrecisionScope bf16(ScorePrecision::kBf16);
    EXPECT_EQ(torch::linear(x, w).scalar_type(), torch::kBFloat16);
    EXPECT_EQ(torch::matmul(x, w.t()).scalar_type(), torch::kBFloat16);
    EXPECT_EQ(torch::matmul(x.to(torch::kDouble), w.t().to(torch::kDouble)).scalar_type(), torch::kDouble);
    // bf16 keeps 8 bits of mantissa: the products agree with fp32 to about 1%.
    const torch::Tensor ref = torch::matmul(x.to(torch::kDouble), w.t().to(torch::kDouble));
    const double err = (torch::linear(x, w).to(torch::kDouble) - ref).abs().max().item<double>();
    EXPECT_LE(err, 0.02 * ref.abs().max().item<double>() + 0.02);
    {
      PrecisionScope nested(ScorePrecision::kBf16);
      EXPECT_EQ(torch::linear(x, w).scalar_type(), torch::kBFloat16);
    }
    EXPECT_TRUE(at::autocast::is_cpu_enabled());  // the inner scope restored the outer's state
  }
  EXPECT_FALSE(at::autocast::is_cpu_enabled());
  EXPECT_EQ(torch::linear(x, w).scalar_type(), torch::kFloat32);
}

}  // namespace
}  // namespace skyear
