#include "bvhtok/torch_support/training_run.hpp"

#include <algorithm>

#include "bvhtok/torch_support/collective.hpp"
#include "bvhtok/torch_support/fused_adamw.hpp"
#include "bvhtok/torch_support/torch_support.hpp"

namespace bvhtok::torch_support {

void TrainingRun::reseed(unsigned seed) {
  torch::manual_seed(seed);
  rng.seed(seed);
  step = 0;
}

void TrainingRun::begin(long warmup_steps, long steps, const std::function<void()>& build) {
  if (fresh) {
    build();
    warmup = std::min(warmup_steps, steps / 10);  // kept by checkpoints
  }
  fresh = false;
}

void TrainingRun::apply_learning_rate(double base) {
  const double lr = base * (warmup > 0 ? std::min(1.0, static_cast<double>(step + 1) / warmup) : 1.0);
  for (auto& group : optimizer->param_groups()) static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
}

void TrainingRun::copy_from(const TrainingRun& other, torch::nn::Module& other_network, torch::nn::Module& network) {
  {
    torch::NoGradGuard no_grad;
    const std::vector<torch::Tensor> mine = state_tensors(network), theirs = state_tensors(other_network);
    for (std::size_t i = 0; i < mine.size() && i < theirs.size(); ++i) mine[i].copy_(theirs[i]);
  }
  const std::vector<torch::Tensor> other_parameters = other_network.parameters(), parameters = network.parameters();
  step = other.step;
  warmup = other.warmup;
  fresh = false;
  rng = other.rng;
  torch_generator = other.torch_generator;
  auto& mine = optimizer->state();
  mine.clear();
  const auto& theirs = other.optimizer->state();
  for (std::size_t i = 0; i < parameters.size() && i < other_parameters.size(); ++i) {
    const auto found = theirs.find(optimizer_state_key(other_parameters[i]));
    if (found == theirs.end()) continue;
    const auto& state = static_cast<const torch::optim::AdamWParamState&>(*found->second);
    auto copy = std::make_unique<torch::optim::AdamWParamState>();
    copy->step(state.step());
    copy->exp_avg(state.exp_avg().clone());
    copy->exp_avg_sq(state.exp_avg_sq().clone());
    if (state.max_exp_avg_sq().defined()) copy->max_exp_avg_sq(state.max_exp_avg_sq().clone());
    mine[optimizer_state_key(parameters[i])] = std::move(copy);
  }
}

Status TrainingRun::save(std::ostream& out) const {
  return save_training_state(out, *optimizer, step, warmup, rng, torch_generator);
}

Status TrainingRun::load(std::istream& in, const std::string& what) {
  RunState run{0, 0, &rng, torch_generator};
  if (Status s = load_training_state(in, *optimizer, run, what); !s) return s;
  step = run.step;
  warmup = run.warmup;
  fresh = false;
  return {};
}

Status TrainingRun::load_weights(std::istream& in, torch::nn::Module& module, const std::string& what,
                                 const std::function<void()>& rebuild) {
  if (Status s = load_module(in, module, what); !s) {
    rebuild();
    return s;
  }
  module.eval();
  fresh = false;
  return {};
}

}  // namespace bvhtok::torch_support
