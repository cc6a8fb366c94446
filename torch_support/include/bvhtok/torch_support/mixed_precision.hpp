// Mixed precision on the CPU through libtorch's autocast: within a MixedPrecision scope the
// convolutions, linear layers and matrix products of this thread take bfloat16 inputs (oneDNN's
// bf16 kernels, float32 sums) while parameters, gradients and optimizer state stay float32.
#pragma once

#include <torch/torch.h>

#include "bvhtok/base/error.hpp"
#include "bvhtok/plugins/precision.hpp"

namespace bvhtok::torch_support {

/// Autocast to bfloat16 on this thread while it lives, when `precision` is BFloat16; nothing for
/// Float32. Restores the thread's previous autocast state (and frees autocast's weight-cast cache).
class MixedPrecision {
 public:
  explicit MixedPrecision(Precision precision);
  ~MixedPrecision();
  MixedPrecision(const MixedPrecision&) = delete;
  MixedPrecision& operator=(const MixedPrecision&) = delete;

 private:
  bool active_ = false;
  bool was_enabled_ = false;
  at::ScalarType was_type_ = at::kBFloat16;
};

/// Float32 on this thread while it lives, inside a MixedPrecision scope: for the code whose decisions
/// bfloat16's 8 mantissa bits would change (the quantizer's nearest-code distances, its statistics).
class FullPrecision {
 public:
  FullPrecision();
  ~FullPrecision();
  FullPrecision(const FullPrecision&) = delete;
  FullPrecision& operator=(const FullPrecision&) = delete;

 private:
  bool was_enabled_ = false;
};

/// OK for Float32; for BFloat16 whether this processor has bfloat16 instructions (require_bf16,
/// the error naming `what`).
Status check_precision(Precision precision, const std::string& what);

}  // namespace bvhtok::torch_support
