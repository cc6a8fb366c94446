#include "bvhtok/torch_support/mixed_precision.hpp"

#include <ATen/autocast_mode.h>

#include "bvhtok/base/cpu_features.hpp"

namespace bvhtok::torch_support {

MixedPrecision::MixedPrecision(Precision precision) : active_(precision == Precision::BFloat16) {
  if (!active_) return;
  was_enabled_ = at::autocast::is_cpu_enabled();
  was_type_ = at::autocast::get_autocast_cpu_dtype();
  at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
  at::autocast::set_cpu_enabled(true);
}

MixedPrecision::~MixedPrecision() {
  if (!active_) return;
  at::autocast::set_cpu_enabled(was_enabled_);
  at::autocast::set_autocast_cpu_dtype(was_type_);
  if (!was_enabled_) at::autocast::clear_cache();
}

FullPrecision::FullPrecision() : was_enabled_(at::autocast::is_cpu_enabled()) { at::autocast::set_cpu_enabled(false); }

FullPrecision::~FullPrecision() { at::autocast::set_cpu_enabled(was_enabled_); }

Status check_precision(Precision precision, const std::string& what) {
  if (precision == Precision::Float32) return {};
  return require_bf16(what);
}

}  // namespace bvhtok::torch_support
