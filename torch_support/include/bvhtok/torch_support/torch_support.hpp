// What the torch plugins (codec/, prior/) share: torch exceptions turned into Errors, the layout
// check that makes a state from another config fail to load, and the training-state archive of a
// run (optimizer moments, step counters, random state) that checkpoints hold. Only code that links
// libtorch includes it (the library bvhtok_torch_support, torch_support/src).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok::torch_support {

/// Runs `body`, turning a torch (or standard) exception into an Error "what: message".
template <class F>
auto guarded(const char* what, F&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const c10::Error& e) {
    return general_error(std::string(what) + ": " + e.what_without_backtrace());
  } catch (const std::exception& e) {
    return general_error(std::string(what) + ": " + e.what());
  }
}

/// Every forward pass allocates activations of several MiB. glibc hands such blocks to mmap and
/// back to the kernel when freed, so each pass touches fresh pages, and on the VMs measured here a
/// first touch costs about 10 us a page: half the time of a forward pass. Keeping freed memory in
/// the heap (for this process, once) lets the passes reuse warm pages. That holds for the heaps of
/// other threads too (thread ranks' training): glibc gives each such thread heaps of 64 MiB and
/// unmaps a heap whose blocks are all free unless the top pad is at least that large.
void keep_freed_memory_in_heap();

/// Runs `work` (which may build networks: building one reseeds libtorch's default generator), then
/// gives that generator back the state it had before: copies of a model for thread ranks leave the
/// run's random draws as they were.
void keeping_torch_generator(const std::function<void()>& work);

/// Before a backward pass: drops every parameter's gradient, so that the pass stores its gradients
/// rather than adding them to zeros (what optimizer.zero_grad() leaves): two passes over every
/// parameter less per step. Call zero_missing_gradients after the pass.
void drop_gradients(torch::nn::Module& module);

/// After a backward pass: zeros for every parameter it gave no gradient, so that the optimizer steps
/// every parameter as after zero_grad().
void zero_missing_gradients(torch::nn::Module& module);

/// Name and shape of every parameter and buffer: libtorch's Module::load replaces tensors whatever
/// their shape, so a state saved with another config is caught by comparing these before and after.
std::vector<std::pair<std::string, std::vector<std::int64_t>>> layout(const torch::nn::Module& module);

/// The counters and random state of a training run, besides the optimizer.
struct RunState {
  long step = 0;     ///< optimisation steps done
  long warmup = 0;   ///< steps of linear warm-up, fixed when the run started
  std::mt19937_64* rng = nullptr;       ///< the run's own generator (batches, resets, corruption)
  bool torch_generator = false;         ///< also torch's default CPU generator (dropout draws from it)
};

/// Writes `optimizer`, the counters, `rng` and (with `torch_generator`) torch's default generator as
/// one libtorch archive.
Status save_training_state(std::ostream& out, const torch::optim::Optimizer& optimizer, long step, long warmup,
                           const std::mt19937_64& rng_state, bool torch_generator);

/// Reads what save_training_state wrote into `optimizer` and `run` (`what` names the model in errors).
Status load_training_state(std::istream& in, torch::optim::Optimizer& optimizer, RunState& run, const std::string& what);

/// Saves every parameter and buffer of `module` as a libtorch archive.
Status save_module(std::ostream& out, const torch::nn::Module& module, const char* what);

/// Loads an archive of save_module into `module`; an error when it is not one or its parameter
/// layout differs from the module's (then the module may hold part of it: rebuild it).
Status load_module(std::istream& in, torch::nn::Module& module, const std::string& what);

}  // namespace bvhtok::torch_support
