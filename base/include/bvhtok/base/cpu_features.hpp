// What the processor can do, for the code paths that depend on it (bfloat16 arithmetic).
#pragma once

#include <string>

#include "bvhtok/base/error.hpp"

/// Put before a function whose loops should run as AVX-512 or AVX2 vector code where the processor
/// has it: GCC compiles the function three times (AVX-512, AVX2, the build's baseline) and picks one
/// at load time. Empty for other compilers and in AddressSanitizer builds.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define BVHTOK_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define BVHTOK_VECTOR_CLONES
#endif

namespace bvhtok {
inline namespace base {

/// Whether this processor has bfloat16 dot-product instructions (AVX512_BF16; processors with AMX-BF16
/// have it too), which oneDNN uses for bf16 convolutions and matrix products. The environment variable
/// BVHTOK_CPU_BF16=0 makes it answer false (to see, on a machine that has them, what a machine
/// without them does); BVHTOK_CPU_BF16=1 does not make it answer true.
bool cpu_has_bf16();

/// The processor's name as /proc/cpuinfo gives it ("model name"), or "this processor" where unknown.
std::string cpu_model_name();

/// OK where cpu_has_bf16(); otherwise an error saying that `what` needs bfloat16 instructions this
/// processor (named) lacks, and that float32 (--precision fp32) works everywhere.
Status require_bf16(const std::string& what);

}  // namespace base
}  // namespace bvhtok
