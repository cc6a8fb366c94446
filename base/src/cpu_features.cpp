#include "bvhtok/base/cpu_features.hpp"

#include <cstdlib>
#include <cstring>
#include <fstream>

namespace bvhtok {
inline namespace base {

bool cpu_has_bf16() {
  const char* forced = std::getenv("BVHTOK_CPU_BF16");
  if (forced && std::strcmp(forced, "0") == 0) return false;
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512bf16");  // every processor with AMX-BF16 has it too
#else
  return false;
#endif
}

std::string cpu_model_name() {
  std::ifstream info("/proc/cpuinfo");
  std::string line;
  while (std::getline(info, line))
    if (line.rfind("model name", 0) == 0) {
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos && colon + 2 <= line.size()) return line.substr(colon + 2);
    }
  return "this processor";
}

Status require_bf16(const std::string& what) {
  if (cpu_has_bf16()) return {};
  return general_error(what + ": precision bf16 needs a processor with bfloat16 instructions (AVX512_BF16 or AMX-BF16), and " +
                       cpu_model_name() + " has none; use --precision fp32 (float32 runs on every processor)");
}

}  // namespace base
}  // namespace bvhtok
