#include "library_file.hpp"

#include <elf.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

namespace bvhtok {
inline namespace plugins {
namespace detail {

namespace {
#if defined(__x86_64__)
constexpr int kMachine = EM_X86_64;
#elif defined(__aarch64__)
constexpr int kMachine = EM_AARCH64;
#else
constexpr int kMachine = -1;  // not checked
#endif

bool ends_within(std::uint64_t offset, std::uint64_t length, std::uint64_t size) {
  return offset <= size && length <= size - offset;
}
}  // namespace

Status check_library_file(const std::string& path) {
  auto fail = [&](const std::string& why) { return file_error(path, "cannot load plugin: " + why); };
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return fail(std::string("cannot open: ") + std::strerror(errno));
  struct stat info {};
  if (::fstat(fileno(f.get()), &info) != 0 || !S_ISREG(info.st_mode)) return fail("not a regular file");
  const auto size = static_cast<std::uint64_t>(info.st_size);
  Elf64_Ehdr header{};
  if (std::fread(&header, 1, sizeof header, f.get()) != sizeof header || std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0)
    return fail("not a shared library (no ELF header)");
  if (header.e_ident[EI_CLASS] != ELFCLASS64) return fail("a 32-bit library; this bvhtok is 64-bit");
  if (header.e_ident[EI_DATA] != ELFDATA2LSB) return fail("a big-endian library; this machine is little-endian");
  if (kMachine >= 0 && header.e_machine != kMachine) return fail("built for another processor architecture");
  if (header.e_type != ET_DYN) return fail("not a shared library (an executable or object file)");
  if (header.e_phentsize != sizeof(Elf64_Phdr) || header.e_phnum == 0 ||
      !ends_within(header.e_phoff, std::uint64_t{header.e_phnum} * sizeof(Elf64_Phdr), size))
    return fail("truncated or damaged: its program headers lie outside the file");
  if (header.e_shoff != 0 && !ends_within(header.e_shoff, std::uint64_t{header.e_shnum} * header.e_shentsize, size))
    return fail("truncated: the file is " + std::to_string(size) + " bytes, shorter than its section headers say");
  std::vector<Elf64_Phdr> segments(header.e_phnum);
  if (std::fseek(f.get(), static_cast<long>(header.e_phoff), SEEK_SET) != 0 ||
      std::fread(segments.data(), sizeof(Elf64_Phdr), segments.size(), f.get()) != segments.size())
    return fail("truncated: cannot read its program headers");
  for (const Elf64_Phdr& segment : segments)
    if ((segment.p_type == PT_LOAD || segment.p_type == PT_DYNAMIC) && !ends_within(segment.p_offset, segment.p_filesz, size))
      return fail("truncated: the file is " + std::to_string(size) + " bytes, but a loadable segment ends at byte " +
                  std::to_string(segment.p_offset + segment.p_filesz));
  return {};
}

}  // namespace detail
}  // namespace plugins
}  // namespace bvhtok
