#include "bvhtok/base/large_buffer.hpp"

#include <sys/mman.h>

#include <cstdlib>

namespace bvhtok {
inline namespace base {
namespace detail {

void* allocate_huge(std::size_t bytes) {
  const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (p == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  ::madvise(p, rounded, MADV_HUGEPAGE);  // advice only: without THP support it is a no-op
#endif
  return p;
}

void free_huge(void* p) { std::free(p); }

}  // namespace detail
}  // namespace base
}  // namespace bvhtok
