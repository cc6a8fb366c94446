// The one training loop of the torch plugins (the codec and the prior): compute threads, the ranks of a
// data-parallel job, every rank starting from rank 0's weights, then step after step up to
// options.steps with validation now and then, a progress report after every step, checkpoints, the
// caller's stop check after every step, and the check that every rank still holds the same weights
// before each checkpoint and at the end.
#pragma once

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/plugins/training.hpp"
#include "bvhtok/torch_support/collective.hpp"
#include "bvhtok/torch_support/torch_support.hpp"

namespace bvhtok::torch_support {

/// What a model gives the loop. `Progress` has the fields step, steps, loss and communication_seconds
/// (CodecTrainProgress, PriorTrainProgress).
template <class Progress>
struct TrainingHooks {
  std::string label;                 ///< the run's errors start with it ("training the prior as rank 1 of 2 ...")
  std::string weights;               ///< names the weights in the same-weights check ("codec (and codebook)", "prior")
  /// Builds a fresh network when there is none and measures what the run needs of the data, before the
  /// weights are shared (every rank calls it, so it may use the collectives).
  std::function<void(Collective&)> prepare;
  std::function<torch::nn::Module&()> network;  ///< the network (after prepare)
  std::function<long()> steps_done;  ///< the model's step counter, advanced by `step`
  /// One optimisation step over a batch drawn for this rank; returns what it measured.
  std::function<Progress(Collective&)> step;
  long validate_every = 0;           ///< steps between validations (and at the last step); 0: never
  /// Fills the validation fields of `progress` (the network is in eval mode meanwhile). Empty: no validation.
  std::function<void(Progress&, Collective&)> validate;
  std::function<void(const Progress&)> progress;  ///< may be empty
};

/// Runs the loop of `hooks` with `options`; errors (torch's too) come back as an Error starting with
/// hooks.label. `given_ranks`: the ranks to train with (thread ranks of run_on_thread_ranks, whose
/// options.threads is then 1); null: those of options.distributed (one process, or a job of processes).
template <class Progress>
Status run_training(const TrainOptions& options, const TrainingHooks<Progress>& hooks, Collective* given_ranks = nullptr) {
  return guarded(hooks.label.c_str(), [&]() -> Status {
    torch::set_num_threads(static_cast<int>(std::max(1u, options.threads)));
    Collective process_ranks(options.distributed);
    Collective& ranks = given_ranks ? *given_ranks : process_ranks;
    hooks.prepare(ranks);
    torch::nn::Module& network = hooks.network();
    ranks.broadcast(state_tensors(network));  // every rank starts from rank 0's weights
    network.train();
    while (hooks.steps_done() < options.steps) {
      Progress p = hooks.step(ranks);
      const long step = hooks.steps_done();
      p.step = step;
      p.steps = options.steps;
      // A loss that is NaN or infinite never recovers: stop before a diverged model is written.
      if (!std::isfinite(p.loss))
        return general_error("training diverged at step " + std::to_string(step) + " (the loss is " + std::to_string(p.loss) +
                             "): no model was written; lower the learning rate or check the data");
      if (hooks.validate && hooks.validate_every > 0 && (step % hooks.validate_every == 0 || step == options.steps)) {
        network.eval();
        hooks.validate(p, ranks);
        network.train();
      }
      p.communication_seconds = ranks.seconds_communicating();
      if (hooks.progress) hooks.progress(p);
      if (options.checkpoint && options.checkpoint_every > 0 && step % options.checkpoint_every == 0 && step < options.steps) {
        if (Status s = check_same_everywhere(ranks, network, hooks.weights); !s) return s;
        if (Status s = options.checkpoint(step); !s) return s;
      }
      if (options.stop_check && step < options.steps)
        if (Status s = options.stop_check(); !s) return s;  // thread ranks past 0 have none: they stop at their next collective
    }
    network.eval();
    return check_same_everywhere(ranks, network, hooks.weights);
  });
}

/// A model's training on `ranks` thread ranks (thread_rank_count): rank 0 is `model`, on the calling
/// thread; `begin()` first starts its run (fresh weights built), then `copy()` makes each other rank's
/// copy of it (weights, optimizer state, step and generators; libtorch's default generator is left as
/// it was). Each rank then runs `train_rank(its model, thread_rank_options(options, rank), progress,
/// its Collective)`, rank 0 with `progress`, the others with none. Errors start with `what`.
template <class Model, class Progress, class Begin, class Copy, class TrainRank>
Status train_on_thread_ranks(Model& model, int ranks, const TrainOptions& options,
                             const std::function<void(const Progress&)>& progress, const char* what, Begin begin, Copy copy,
                             TrainRank train_rank) {
  std::vector<std::unique_ptr<Model>> others;  // ranks 1..
  if (Status s = guarded(what, [&]() -> Status {
        begin();
        keeping_torch_generator([&] {
          for (int r = 1; r < ranks; ++r) others.push_back(copy());
        });
        return {};
      });
      !s)
    return s;
  return run_on_thread_ranks(ranks, [&](Collective& rank) -> Status {
    const TrainOptions rank_options = thread_rank_options(options, rank.rank());
    if (rank.rank() == 0) return train_rank(model, rank_options, progress, rank);
    return train_rank(*others[static_cast<std::size_t>(rank.rank() - 1)], rank_options, std::function<void(const Progress&)>{}, rank);
  });
}

}  // namespace bvhtok::torch_support
