// The number format a plugin computes in: float32 everywhere, or bfloat16 (8 exponent and 7 mantissa
// bits) on processors with bfloat16 instructions. Part of the plugin interface (kPluginInterfaceVersion).
#pragma once

#include <string>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace plugins {

/// Float32: every product and sum in float32. BFloat16: the convolutions' and matrix products'
/// inputs rounded to bfloat16, their sums accumulated in float32; weights, optimizer moments and
/// codebook statistics stay float32 ("mixed precision").
enum class Precision { Float32, BFloat16 };

/// "fp32" or "bf16", as the config key and --precision spell them.
const char* precision_name(Precision precision);

/// "fp32" / "float32" or "bf16" / "bfloat16"; anything else is an error naming the accepted values.
Expected<Precision> parse_precision(const std::string& text);

}  // namespace plugins
}  // namespace bvhtok
