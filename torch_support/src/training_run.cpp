#include "bvhtok/torch_support/training_run.hpp"

#include <algorithm>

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
