// What the torch plugins (codec/, prior/) share: torch exceptions turned into Errors, the layout
// check that makes a state from another config fail to load, and the training-state archive of a
// run (optimizer moments, step counters, random state) that checkpoints hold. Header-only; only
// code that links libtorch includes it.
#pragma once

#include <torch/torch.h>

#include <malloc.h>

#include <mutex>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bvhtok/skeleton/error.hpp"

namespace bvhtok::torch_support {

/// Runs `body`, turning a torch (or standard) exception into an Error "what: message".
template <class F>
auto guarded(const char* what, F&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const c10::Error& e) {
    return Error{"", 0, 0, std::string(what) + ": " + e.what_without_backtrace()};
  } catch (const std::exception& e) {
    return Error{"", 0, 0, std::string(what) + ": " + e.what()};
  }
}

/// Every forward pass allocates activations of several MiB. glibc hands such blocks to mmap and
/// back to the kernel when freed, so each pass touches fresh pages, and on the VMs measured here a
/// first touch costs about 10 us a page: half the time of a forward pass. Keeping freed memory in
/// the heap (for this process, once) lets the passes reuse warm pages.
inline void keep_freed_memory_in_heap() {
  static std::once_flag once;
  std::call_once(once, [] {
    constexpr int kOneGiB = 1 << 30;
    mallopt(M_MMAP_THRESHOLD, kOneGiB);
    mallopt(M_TRIM_THRESHOLD, kOneGiB);
  });
}

/// Name and shape of every parameter and buffer: libtorch's Module::load replaces tensors whatever
/// their shape, so a state saved with another config is caught by comparing these before and after.
inline std::vector<std::pair<std::string, std::vector<std::int64_t>>> layout(const torch::nn::Module& module) {
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> out;
  for (const auto& p : module.named_parameters()) out.emplace_back(p.key(), p.value().sizes().vec());
  for (const auto& b : module.named_buffers()) out.emplace_back(b.key(), b.value().sizes().vec());
  return out;
}

/// The counters and random state of a training run, besides the optimizer.
struct RunState {
  long step = 0;     ///< optimisation steps done
  long warmup = 0;   ///< steps of linear warm-up, fixed when the run started
  std::mt19937_64* rng = nullptr;       ///< the run's own generator (batches, resets, corruption)
  bool torch_generator = false;         ///< also torch's default CPU generator (dropout draws from it)
};

/// Writes `optimizer`, the counters, `rng` and (with `torch_generator`) torch's default generator as
/// one libtorch archive.
inline Status save_training_state(std::ostream& out, const torch::optim::Optimizer& optimizer, long step, long warmup,
                                  const std::mt19937_64& rng_state, bool torch_generator) {
  const RunState run{step, warmup, nullptr, torch_generator};
  return guarded("saving the training state", [&]() -> Status {
    torch::serialize::OutputArchive archive, moments;
    optimizer.save(moments);
    archive.write("optimizer", moments);
    archive.write("step", torch::tensor(static_cast<std::int64_t>(run.step)));
    archive.write("warmup", torch::tensor(static_cast<std::int64_t>(run.warmup)));
    std::ostringstream rng;
    rng << rng_state;
    const std::string text = rng.str();
    archive.write("rng", torch::tensor(std::vector<std::uint8_t>(text.begin(), text.end())));
    if (run.torch_generator) {
      at::Generator generator = at::detail::getDefaultCPUGenerator();
      std::lock_guard<std::mutex> lock(generator.mutex());
      archive.write("torch_rng", generator.get_state());
    }
    archive.save_to(out);
    return {};
  });
}

/// Reads what save_training_state wrote into `optimizer` and `run` (`what` names the model in errors).
inline Status load_training_state(std::istream& in, torch::optim::Optimizer& optimizer, RunState& run, const std::string& what) {
  return guarded(("the training state does not fit this " + what).c_str(), [&]() -> Status {
    torch::serialize::InputArchive archive, moments;
    archive.load_from(in);
    archive.read("optimizer", moments);
    optimizer.load(moments);
    torch::Tensor step, warmup, rng;
    archive.read("step", step);
    archive.read("warmup", warmup);
    archive.read("rng", rng);
    if (run.torch_generator) {
      torch::Tensor state;
      archive.read("torch_rng", state);
      at::Generator generator = at::detail::getDefaultCPUGenerator();
      std::lock_guard<std::mutex> lock(generator.mutex());
      generator.set_state(state);
    }
    run.step = step.item<std::int64_t>();
    run.warmup = warmup.item<std::int64_t>();
    rng = rng.contiguous();
    std::istringstream text(std::string(rng.data_ptr<std::uint8_t>(), rng.data_ptr<std::uint8_t>() + rng.numel()));
    text >> *run.rng;
    if (!text) return Error{"", 0, 0, "the random state in the checkpoint is malformed"};
    return {};
  });
}

/// Saves every parameter and buffer of `module` as a libtorch archive.
inline Status save_module(std::ostream& out, const torch::nn::Module& module, const char* what) {
  return guarded(what, [&]() -> Status {
    torch::serialize::OutputArchive archive;
    module.save(archive);
    archive.save_to(out);
    return {};
  });
}

/// Loads an archive of save_module into `module`; an error when it is not one or its parameter
/// layout differs from the module's (then the module may hold part of it: rebuild it).
inline Status load_module(std::istream& in, torch::nn::Module& module, const std::string& what) {
  const auto expected = layout(module);
  Status status = guarded(("the " + what + " state is not a libtorch archive of this " + what).c_str(), [&]() -> Status {
    torch::serialize::InputArchive archive;
    archive.load_from(in);
    module.load(archive);
    return {};
  });
  if (status && layout(module) != expected)
    return Error{"", 0, 0, "the " + what + " state was saved with another network shape than this config"};
  return status;
}

}  // namespace bvhtok::torch_support
