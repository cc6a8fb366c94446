// Helpers for the libFuzzer harnesses of path-based readers (tests/fuzz/fuzz_*_reader.cpp): the
// readers take a path, so each execution writes the fuzz input to a file first.
//   MemFile  an anonymous in-memory file (memfd_create), opened by the reader as "/proc/self/fd/N":
//            truncated and rewritten on every execution, nothing on disk, nothing left behind.
//   TempDir  a per-process directory (under /dev/shm when it exists, else $TMPDIR or /tmp), for
//            readers that take a folder (they append a fixed file name) and for writers that replace
//            their target atomically (temporary file + rename beside it, impossible in /proc/self/fd).
//            Round-trip copies must be removed after reading them back (TempDir::remove).
//            Removed at exit; a crashed run leaves it behind (bvhtok-fuzz-*).
#pragma once

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

namespace fuzz_files {

[[noreturn]] inline void setup_failed(const char* what) {
  std::fprintf(stderr, "fuzz harness setup: %s: %s\n", what, std::strerror(errno));
  std::abort();
}

// Writes all of `size` bytes at offset 0 of `fd`, after truncating it to 0.
inline void rewrite(int fd, const std::uint8_t* data, std::size_t size) {
  if (::ftruncate(fd, 0) != 0) setup_failed("ftruncate");
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) setup_failed("pwrite");
    done += static_cast<std::size_t>(n);
  }
}

class MemFile {
 public:
  explicit MemFile(const char* name) : fd_(static_cast<int>(::memfd_create(name, MFD_CLOEXEC))) {
    if (fd_ < 0) setup_failed("memfd_create");
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;
  ~MemFile() { ::close(fd_); }

  const std::string& path() const { return path_; }
  void write(const std::uint8_t* data, std::size_t size) { rewrite(fd_, data, size); }
  void write(const std::string& bytes) { write(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()); }

 private:
  int fd_;
  std::string path_;
};

class TempDir {
 public:
  TempDir() {
    std::string base = "/tmp";
    if (const char* t = std::getenv("TMPDIR"); t && *t) base = t;
    std::error_code ec;
    if (std::filesystem::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0) base = "/dev/shm";
    std::string pattern = base + "/bvhtok-fuzz-XXXXXX";
    if (!::mkdtemp(pattern.data())) setup_failed("mkdtemp");
    path_ = pattern;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }

  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  // Replaces the file `name` in the folder with the bytes (opened with O_TRUNC, not renamed).
  void write(const std::string& name, const std::uint8_t* data, std::size_t size) const {
    const int fd = ::open(file(name).c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0) setup_failed("open in the temporary folder");
    rewrite(fd, data, size);
    ::close(fd);
  }
  // Removes the file `name` from the folder (if there). Round-trip copies are removed after each
  // execution: bvhtok remembers every file it reads as an input of the run and refuses to write over
  // one (base/files.hpp), so a copy left in place would make the next execution's write fail.
  void remove(const std::string& name) const { ::unlink(file(name).c_str()); }

 private:
  std::string path_;
};

}  // namespace fuzz_files
