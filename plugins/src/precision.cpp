#include "bvhtok/plugins/precision.hpp"

namespace bvhtok {
inline namespace plugins {

const char* precision_name(Precision precision) { return precision == Precision::BFloat16 ? "bf16" : "fp32"; }

Expected<Precision> parse_precision(const std::string& text) {
  if (text == "fp32" || text == "float32") return Precision::Float32;
  if (text == "bf16" || text == "bfloat16") return Precision::BFloat16;
  return general_error("precision '" + text + "' is not one of fp32, bf16");
}

}  // namespace plugins
}  // namespace bvhtok
