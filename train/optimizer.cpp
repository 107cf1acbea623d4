// The trainer's optimiser (see optimizer.h).
#include "train/optimizer.h"

namespace skyear {

std::unique_ptr<torch::optim::AdamW> MakeOptimizer(const Mae& mae, const TrainOptions& t) {
  auto group_options = [&](double weight_decay) {
    auto o = std::make_unique<torch::optim::AdamWOptions>(t.peak_lr());
    o->betas({t.beta1, t.beta2}).weight_decay(weight_decay);
    return o;
  };
  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(mae.DecayParameters(), group_options(t.weight_decay));
  groups.emplace_back(mae.NoDecayParameters(), group_options(0.0));
  return std::make_unique<torch::optim::AdamW>(std::move(groups),
                                               torch::optim::AdamWOptions(t.peak_lr()).betas({t.beta1, t.beta2}));
}

void SetLearningRate(torch::optim::Optimizer& optimizer, double lr) {
  for (auto& g : optimizer.param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
}

}  // namespace skyear
