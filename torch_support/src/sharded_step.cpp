#include "bvhtok/torch_support/sharded_step.hpp"

#include <algorithm>
#include <stdexcept>

#include "adamw_pass.hpp"
#include "bvhtok/torch_support/fused_adamw.hpp"
#include "bvhtok/torch_support/torch_support.hpp"

namespace bvhtok::torch_support {

namespace {

// What a thread rank brings to the shared step: its prepared pass, or null where its optimizer
// could not prepare one.
struct RankStep {
  const AdamWPass* pass = nullptr;
};

// Rank `rank`'s share of the step of `all` ranks: the spans whose first element, counted over all
// spans, falls in [E rank / R, E (rank + 1) / R) for E elements in all and R ranks. False where no
// rank prepared a pass (then none ran).
bool run_share(const std::vector<const void*>& all, int rank) {
  std::vector<const AdamWPass*> passes;
  for (const void* slot : all) passes.push_back(static_cast<const RankStep*>(slot)->pass);
  if (std::all_of(passes.begin(), passes.end(), [](const AdamWPass* p) { return p == nullptr; })) return false;
  for (const AdamWPass* p : passes)
    if (!p || p->spans.size() != passes[0]->spans.size())
      throw std::logic_error("sum_gradients_and_step: the thread ranks' optimizers hold different parameters");
  const std::vector<AdamWSpan>& spans = passes[0]->spans;
  std::int64_t elements = 0;
  for (const AdamWSpan& s : spans) elements += s.count;
  const auto ranks = static_cast<std::int64_t>(all.size());
  const std::int64_t begin = elements * rank / ranks, end = elements * (rank + 1) / ranks;
  std::vector<const AdamWSpan*> same_span(all.size());
  std::int64_t first = 0;  // of span i, over all spans
  for (std::size_t i = 0; i < spans.size(); first += spans[i].count, ++i) {
    if (first < begin || first >= end) continue;
    for (std::size_t r = 0; r < passes.size(); ++r) {
      same_span[r] = &passes[r]->spans[i];
      if (same_span[r]->count != spans[i].count)
        throw std::logic_error("sum_gradients_and_step: the thread ranks' parameters differ in size");
    }
    adamw_update_summed(same_span.data(), static_cast<int>(same_span.size()));
  }
  return true;
}

}  // namespace

void sum_gradients_and_step(Collective& ranks, torch::nn::Module& module, torch::optim::Optimizer& optimizer) {
  auto* fused = dynamic_cast<FusedAdamW*>(&optimizer);
  if (!ranks.distributed() || !ranks.shares_data() || !fused) {
    sum_gradients(ranks, module);
    optimizer.step();
    return;
  }
  zero_missing_gradients(module);  // every rank steps every parameter, as after sum_gradients
  AdamWPass pass;
  RankStep mine;
  if (fused->prepare_pass(pass)) mine.pass = &pass;
  bool shared = false;
  ranks.meet_threads(&mine, [&](const std::vector<const void*>& all) { shared = run_share(all, ranks.rank()); });
  if (shared) return;
  sum_gradients(ranks, module);  // no rank's optimizer takes the fused pass (amsgrad, other types): every rank steps apart
  optimizer.step();
}

}  // namespace bvhtok::torch_support
