// How every trainable plugin (codec, prior, motion embedder) is asked to train: one options type for
// all three kinds, part of the plugin interface (kPluginInterfaceVersion in codec.hpp).
#pragma once

#include <functional>

#include "bvhtok/base/error.hpp"
#include "bvhtok/plugins/distributed.hpp"

namespace bvhtok {
inline namespace plugins {

/// The options of a training run.
struct TrainOptions {
  long steps = 1000;          ///< total optimisation steps (a resumed run continues up to this count)
  unsigned seed = 0;          ///< for reproducible runs (bit-identical on one thread)
  unsigned threads = 1;       ///< compute threads the plugin may use
  long checkpoint_every = 0;  ///< steps between calls of `checkpoint`; 0: never
  /// Called by the plugin after step `step` every `checkpoint_every` steps (the caller saves the
  /// plugin's state and training state then); an error stops training with that error. May be empty.
  std::function<Status(long step)> checkpoint;
  /// Called by the plugin between steps (the built-in ones: after every step); an error stops training
  /// at once with that error, e.g. when another part of a `parts` codec trained alongside has failed.
  /// May be empty; a plugin that never calls it stops at its next checkpoint or at the end instead.
  std::function<Status()> stop_check;
  /// Data-parallel training: every rank calls train() with its own shard of the data and the same
  /// options; the ranks end with identical weights. A plugin that cannot train on several processes
  /// refuses a distributed job with an error (embedders always train on one process).
  DistributedOptions distributed;
};

}  // namespace plugins
}  // namespace bvhtok
