#include "bvhtok/torch_support/torch_support.hpp"

#include <ATen/CPUGeneratorImpl.h>

#include <malloc.h>

#include <mutex>
#include <sstream>

namespace bvhtok::torch_support {

void keep_freed_memory_in_heap() {
  static std::once_flag once;
  std::call_once(once, [] {
    constexpr int kOneGiB = 1 << 30, kThreadHeap = 64 << 20;  // glibc's HEAP_MAX_SIZE on 64-bit machines
    mallopt(M_MMAP_THRESHOLD, kOneGiB);
    mallopt(M_TRIM_THRESHOLD, kOneGiB);
    mallopt(M_TOP_PAD, kThreadHeap);
  });
}

void keeping_torch_generator(const std::function<void()>& work) {
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  const at::Tensor state = generator.get_state();
  work();
  generator.set_state(state);
}

void drop_gradients(torch::nn::Module& module) {
  for (torch::Tensor& p : module.parameters()) p.mutable_grad().reset();
}

void zero_missing_gradients(torch::nn::Module& module) {
  for (torch::Tensor& p : module.parameters())
    if (!p.mutable_grad().defined()) p.mutable_grad() = torch::zeros_like(p);
}

std::vector<std::pair<std::string, std::vector<std::int64_t>>> layout(const torch::nn::Module& module) {
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> out;
  for (const auto& p : module.named_parameters()) out.emplace_back(p.key(), p.value().sizes().vec());
  for (const auto& b : module.named_buffers()) out.emplace_back(b.key(), b.value().sizes().vec());
  return out;
}

Status save_training_state(std::ostream& out, const torch::optim::Optimizer& optimizer, long step, long warmup,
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

Status load_training_state(std::istream& in, torch::optim::Optimizer& optimizer, RunState& run, const std::string& what) {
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
    if (!text) return general_error("the random state in the checkpoint is malformed");
    return {};
  });
}

Status save_module(std::ostream& out, const torch::nn::Module& module, const char* what) {
  return guarded(what, [&]() -> Status {
    torch::serialize::OutputArchive archive;
    module.save(archive);
    archive.save_to(out);
    return {};
  });
}

Status load_module(std::istream& in, torch::nn::Module& module, const std::string& what) {
  const auto expected = layout(module);
  Status status = guarded(("the " + what + " state is not a libtorch archive of this " + what).c_str(), [&]() -> Status {
    torch::serialize::InputArchive archive;
    archive.load_from(in);
    module.load(archive);
    return {};
  });
  if (status && layout(module) != expected)
    return general_error("the " + what + " state was saved with another network shape than this config");
  return status;
}

}  // namespace bvhtok::torch_support
