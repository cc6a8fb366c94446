// LargeVector and advise_huge_pages: big arrays filled with one page fault per 2 MiB where the kernel
// gives transparent huge pages (THP "always" or "madvise"), one per 4 KiB where it does not ("never").
#include <doctest/doctest.h>

#include <sys/resource.h>

#include <fstream>
#include <string>
#include <vector>

#include "bvhtok/base/large_buffer.hpp"

using namespace bvhtok;

namespace {
long minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

// Whether this kernel gives huge pages to memory advised MADV_HUGEPAGE.
bool kernel_has_thp() {
  std::ifstream setting("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string text;
  std::getline(setting, text);
  return !text.empty() && text.find("[never]") == std::string::npos;
}

constexpr std::size_t kFloats = std::size_t{64} << 18;  // 64 MiB: 16,384 pages of 4 KiB, 32 huge pages

// How many times fewer faults huge pages must give. Under AddressSanitizer its shadow memory (an
// eighth of the array, 4 KiB pages) and its own allocator add faults to both sides.
#if defined(__SANITIZE_ADDRESS__)
constexpr long kFewer = 3;
#else
constexpr long kFewer = 4;
#endif

// Faults of filling a plain reserved vector of kFloats (4 KiB pages; with AddressSanitizer, its
// shadow memory's faults too, which the huge-page figures then also hold: they are compared with this).
long plain_vector_faults() {
  std::vector<float> plain;
  plain.reserve(kFloats);
  const long before = minor_faults();
  plain.resize(kFloats, 1.f);
  return minor_faults() - before;
}
}  // namespace

TEST_CASE("advise_huge_pages: a reserved vector filled with few page faults where THP is on; small and odd ranges are fine") {
  const long plain_faults = plain_vector_faults();
  std::vector<float> advised;
  advised.reserve(kFloats);
  advise_huge_pages(advised.data(), advised.capacity() * sizeof(float));
  const long before = minor_faults();
  advised.resize(kFloats, 1.f);
  const long advised_faults = minor_faults() - before;
  const std::string thp = kernel_has_thp() ? "on" : "off";
  MESSAGE("faults filling 64 MiB: " << plain_faults << " plain, " << advised_faults << " advised (THP " << thp << ")");
  CHECK(plain_faults > 8000);  // 4 KiB pages (glibc maps big blocks without huge-page advice)
  if (kernel_has_thp())
    CHECK(advised_faults * kFewer < plain_faults);  // 2 MiB pages (measured: 543 against 16,384; 2,589 against 18,430 under ASan)
  else
    CHECK(advised_faults * 4 > plain_faults * 3);  // the advice changes nothing, and breaks nothing
  CHECK(advised == std::vector<float>(kFloats, 1.f));

  std::vector<char> small(100);
  advise_huge_pages(small.data(), small.size());  // less than two huge pages: nothing
  advise_huge_pages(small.data() + 1, 0);
  CHECK(small.size() == 100);
}

TEST_CASE("LargeVector: big allocations on huge pages where THP is on") {
  const long plain_faults = plain_vector_faults();
  const long before = minor_faults();
  LargeVector<float> values(kFloats, 2.f);
  const long faults = minor_faults() - before;
  MESSAGE("faults filling a 64 MiB LargeVector: " << faults << " (a plain vector: " << plain_faults << ")");
  if (kernel_has_thp())
    CHECK(faults * (kFewer - 1) < plain_faults);  // measured: 34 against 16,384; 4,708 against 18,430 under ASan
  else
    CHECK(faults * 4 > plain_faults * 3);
  CHECK(values[kFloats - 1] == 2.f);
}
