// LargeVector<T>: a std::vector whose big allocations (2 MiB and more) are 2 MiB aligned and marked
// for transparent huge pages (madvise MADV_HUGEPAGE). Clips of many frames fill arrays of tens of
// megabytes once; with 4 KiB pages the first touch of each page dominates the time on virtual
// machines (about 10 us a page measured here), with huge pages it is 512 times fewer faults.
// Small allocations go through std::allocator unchanged.
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <vector>

namespace bvhtok {
inline namespace base {

namespace detail {
/// Allocates `bytes` (>= kHugePage) 2 MiB-aligned and advises huge pages; throws std::bad_alloc.
void* allocate_huge(std::size_t bytes);
void free_huge(void* p);
constexpr std::size_t kHugePage = std::size_t(2) << 20;
}  // namespace detail

template <class T>
struct LargeAllocator {
  using value_type = T;
  LargeAllocator() = default;
  template <class U>
  LargeAllocator(const LargeAllocator<U>&) {}  // NOLINT: rebinding
  T* allocate(std::size_t n) {
    if (n * sizeof(T) >= detail::kHugePage) return static_cast<T*>(detail::allocate_huge(n * sizeof(T)));
    return std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) >= detail::kHugePage) detail::free_huge(p);
    else std::allocator<T>().deallocate(p, n);
  }
  template <class U>
  bool operator==(const LargeAllocator<U>&) const { return true; }
  template <class U>
  bool operator!=(const LargeAllocator<U>&) const { return false; }
};

/// The vector type of bvhtok's per-frame arrays (channel values, poses).
template <class T>
using LargeVector = std::vector<T, LargeAllocator<T>>;

/// Marks the whole 2 MiB pages inside [data, data + bytes) of memory this process owns (a big
/// std::vector's reserved storage, say, before it is filled) for transparent huge pages, so that
/// filling it costs one page fault per 2 MiB instead of one per 4 KiB. Advice only: nothing for
/// less than two huge pages, nor where the kernel has no THP.
void advise_huge_pages(void* data, std::size_t bytes);

}  // namespace base
}  // namespace bvhtok
