// What a torch model's training keeps between steps and across checkpoints (the codec's and the
// prior's alike): the AdamW optimizer (a FusedAdamW), the step counter, the warm-up length, the run's own random
// generator, and whether the weights are still fresh.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <iosfwd>
#include <memory>
#include <random>
#include <string>

#include "bvhtok/base/error.hpp"
#include "bvhtok/torch_support/fused_adamw.hpp"

namespace bvhtok::torch_support {

struct TrainingRun {
  std::unique_ptr<torch::optim::AdamW> optimizer;  ///< a FusedAdamW in training; libtorch's AdamW reads its archives
  long step = 0;       ///< optimisation steps done
  long warmup = 0;     ///< steps of linear warm-up, fixed when a run starts
  bool fresh = true;   ///< weights neither trained nor loaded yet: the next training run initialises them
  std::mt19937_64 rng;  ///< the run's own generator (batches, resets, corruption)
  bool torch_generator = false;  ///< checkpoints also keep torch's default CPU generator (dropout draws from it)

  /// Seeds libtorch and `rng` with `seed` and sets the step to 0: the start of a network's life.
  void reseed(unsigned seed);
  /// At the start of a training run: fresh weights are built by `build` (with the run's seed) and
  /// the warm-up is fixed at min(warmup_steps, steps / 10); then the weights are no longer fresh.
  void begin(long warmup_steps, long steps, const std::function<void()>& build);
  /// Sets the optimizer's learning rate for the next step: `base`, ramped linearly over the warm-up.
  void apply_learning_rate(double base);
  /// The optimizer, counters and generators as one libtorch archive.
  Status save(std::ostream& out) const;
  /// Becomes a copy of `other` (a run of the same network on another rank), and `network` of
  /// `other_network`: counters, generator, every parameter and buffer, and the optimizer's state of
  /// each parameter (copied from that of the other's parameter in the same place); the weights are
  /// then not fresh.
  void copy_from(const TrainingRun& other, torch::nn::Module& other_network, torch::nn::Module& network);
  /// Reads what save() wrote (`what` names the model in errors); the weights are then not fresh.
  Status load(std::istream& in, const std::string& what);
  /// Loads `module`'s weights (torch_support::load_module); on failure `rebuild` makes a whole network
  /// again (never a half-loaded one) and the error is returned; on success `module` is in eval mode.
  Status load_weights(std::istream& in, torch::nn::Module& module, const std::string& what,
                      const std::function<void()>& rebuild);
};

}  // namespace bvhtok::torch_support
