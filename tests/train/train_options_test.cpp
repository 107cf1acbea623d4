// Tests for train/train_options: the learning-rate law and validation.
#include "train/train_options.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace skyear {
namespace {

TEST(TrainOptionsTest, WarmupThenCosine) {
  TrainOptions o;
  o.epochs = 10;
  o.batch_size = 64;
  o.samples_per_epoch = 640;  // 10 steps per epoch, 100 in all
  o.warmup_epochs = 2;        // 20 warm-up steps
  o.base_lr = 2.56e-4;        // peak = 2.56e-4 * 64 / 256 = 6.4e-5
  EXPECT_DOUBLE_EQ(o.peak_lr(), 6.4e-5);
  EXPECT_NEAR(LearningRateAt(o, 0), 6.4e-5 / 20, 1e-12);
  EXPECT_NEAR(LearningRateAt(o, 19), 6.4e-5, 1e-12);
  EXPECT_NEAR(LearningRateAt(o, 20), 6.4e-5, 1e-12);
  EXPECT_NEAR(LearningRateAt(o, 60), 6.4e-5 * 0.5, 1e-12);  // half-way through the cosine
  EXPECT_NEAR(LearningRateAt(o, 100), 0.0, 1e-12);
  for (int64_t s = 21; s < 100; ++s) EXPECT_LT(LearningRateAt(o, s), LearningRateAt(o, s - 1)) << s;
}

TEST(TrainOptionsTest, ValidationNamesTheKey) {
  TrainOptions o;
  o.samples_per_epoch = 10;
  try {
    o.Validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("train.samples_per_epoch: expected >= batch_size (64), got 10"), std::string::npos);
  }
}

}  // namespace
}  // namespace skyear
