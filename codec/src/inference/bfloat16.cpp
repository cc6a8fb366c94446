#include "inference/bfloat16.hpp"

#include <ATen/Parallel.h>

#include <algorithm>

#include "bvhtok/base/bfloat16.hpp"

namespace bvhtok::codec {

void to_bfloat16(const float* in, std::int64_t count, std::uint16_t* out) {
  constexpr std::int64_t kGrain = std::int64_t{1} << 15;
  at::parallel_for(0, (count + kGrain - 1) / kGrain, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t b = begin; b < end; ++b) {
      const std::int64_t first = b * kGrain;
      round_to_bfloat16(in + first, std::min(kGrain, count - first), out + first);
    }
  });
}

}  // namespace bvhtok::codec
