#include "bvhtok/base/files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <new>
#include <set>
#include <tuple>
#include <utility>

#include "bvhtok/base/large_buffer.hpp"
#include "bvhtok/base/notice.hpp"

namespace bvhtok {
inline namespace base {

namespace fs = std::filesystem;

namespace {

Error io_error(const std::string& path, const std::string& what) {
  return file_error(path, what + ": " + std::strerror(errno));
}

// The inputs of this run, by device and inode (so every name of a file is the same input) and the time
// of its last modification (so a new file that reuses the inode of a deleted input is not taken for it).
using FileId = std::tuple<dev_t, ino_t, long long, long long>;
FileId file_id(const struct stat& info) { return {info.st_dev, info.st_ino, info.st_mtim.tv_sec, info.st_mtim.tv_nsec}; }
struct Inputs {
  std::atomic<bool> guarded{false};
  std::mutex mutex;
  std::set<FileId> files;
};
Inputs& inputs() {
  static Inputs i;
  return i;
}

bool same_file(const struct stat& a, const struct stat& b) { return a.st_dev == b.st_dev && a.st_ino == b.st_ino; }

bool is_stream(const struct stat& info) { return S_ISCHR(info.st_mode) || S_ISFIFO(info.st_mode) || S_ISSOCK(info.st_mode) || S_ISBLK(info.st_mode); }

Error refused_input(const std::string& path) {
  return file_error(path, "is an input of this command: refusing to overwrite it (choose another output path)");
}

// The folder part of `path` ("" for a bare name) and the name part.
std::pair<std::string, std::string> split_path(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return {std::string(), path};
  return {path.substr(0, slash == 0 ? 1 : slash), path.substr(slash + 1)};
}

std::string join(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  return dir == "/" ? "/" + name : dir + "/" + name;
}

Status write_all(int fd, const char* p, std::size_t left, const std::string& path) {
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return io_error(path, "write failed");
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return {};
}

}  // namespace

void guard_inputs() { inputs().guarded = true; }

void remember_input(const std::string& path) {
  if (!inputs().guarded) return;
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) return;
  std::lock_guard<std::mutex> lock(inputs().mutex);
  inputs().files.insert(file_id(info));
}

bool is_remembered_input(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) return false;
  std::lock_guard<std::mutex> lock(inputs().mutex);
  return inputs().files.count(file_id(info)) > 0;
}

Status check_output_path(const std::string& output, const std::vector<std::string>& inputs_of_command) {
  if (output.empty()) return {};
  struct stat info {};
  if (::stat(output.c_str(), &info) == 0) {
    if (S_ISDIR(info.st_mode)) return file_error(output, "is a folder: give the path of a file to write");
    if (is_stream(info)) return {};
    for (const std::string& input : inputs_of_command) {
      struct stat other {};
      if (!input.empty() && ::stat(input.c_str(), &other) == 0 && same_file(info, other)) return refused_input(output);
    }
    if (is_remembered_input(output)) return refused_input(output);
  } else {
    // Not there yet: it may still name an input that is also missing; compare the paths themselves.
    std::error_code ec;
    const fs::path normal = fs::weakly_canonical(output, ec);
    for (const std::string& input : inputs_of_command)
      if (!ec && !input.empty() && fs::weakly_canonical(input, ec) == normal) return refused_input(output);
  }
  if (output.back() == '/') return file_error(output, "names a folder: give the path of a file to write");
  const std::string dir = split_path(output).first;
  const std::string folder = dir.empty() ? "." : dir;
  struct stat dir_info {};
  if (::stat(folder.c_str(), &dir_info) != 0) return io_error(output, "cannot write into " + folder);
  if (!S_ISDIR(dir_info.st_mode)) return file_error(output, "cannot write into " + folder + ": not a folder");
  if (::access(folder.c_str(), W_OK | X_OK) != 0) return io_error(output, "cannot write into " + folder);
  return {};
}

Expected<OutputFile> OutputFile::create(const std::string& path) {
  OutputFile out;
  out.path_ = path;
  if (path.empty() || path.back() == '/') return file_error(path, "output path names a folder, not a file");
  out.target_ = path;
  struct stat info {};
  if (::lstat(path.c_str(), &info) == 0 && S_ISLNK(info.st_mode)) {
    // Follow the link: the file it names is replaced and the link stays a link.
    char resolved[PATH_MAX];
    if (::realpath(path.c_str(), resolved)) out.target_ = resolved;
  }
  if (::stat(out.target_.c_str(), &info) == 0) {
    if (S_ISDIR(info.st_mode)) return file_error(path, "is a folder, not a file");
    out.direct_ = is_stream(info);
    if (!out.direct_ && is_remembered_input(out.target_)) return refused_input(path);
  }
  std::string prefix;
  if (out.direct_) {
    // A device or pipe is written into on commit; until then the bytes wait in the temporary folder.
    const char* tmpdir = std::getenv("TMPDIR");
    prefix = std::string(tmpdir && *tmpdir ? tmpdir : "/tmp") + "/bvhtok.tmp-";
  } else {
    const auto [dir, name] = split_path(out.target_);
    const std::string beside = "." + name + ".tmp-";
    for (const std::string& stale : remove_stale_temporaries(dir, beside))
      notice("removed " + stale + ", a temporary left by an interrupted earlier run");
    prefix = join(dir, beside);
  }
  CreatedTemporary temp;
  if (!create_temporary(prefix, false, temp)) return io_error(path, "cannot create a temporary file beside it");
  out.fd_ = temp.fd;
  out.temp_ = std::move(temp.path);
  out.registration_ = std::move(temp.registration);
  return out;
}

OutputFile::OutputFile(OutputFile&& other) noexcept { *this = std::move(other); }

OutputFile& OutputFile::operator=(OutputFile&& other) noexcept {
  if (this == &other) return *this;
  discard();
  path_ = std::move(other.path_);
  target_ = std::move(other.target_);
  temp_ = std::move(other.temp_);
  direct_ = other.direct_;
  fd_ = std::exchange(other.fd_, -1);
  registration_ = std::move(other.registration_);
  other.temp_.clear();
  return *this;
}

OutputFile::~OutputFile() { discard(); }

void OutputFile::discard() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
  registration_.release();
}

Status OutputFile::write(std::string_view bytes) {
  if (fd_ < 0) return file_error(path_, "write after the file was finished or failed");
  Status s = write_all(fd_, bytes.data(), bytes.size(), path_);
  if (!s) discard();
  return s;
}

Status OutputFile::write_at(std::size_t offset, std::string_view bytes) {
  if (fd_ < 0) return file_error(path_, "write after the file was finished or failed");
  const off_t end = ::lseek(fd_, 0, SEEK_CUR);
  Status s = ::lseek(fd_, static_cast<off_t>(offset), SEEK_SET) < 0 ? io_error(path_, "seek failed")
                                                                     : write_all(fd_, bytes.data(), bytes.size(), path_);
  if (s && ::lseek(fd_, end, SEEK_SET) < 0) s = io_error(path_, "seek failed");
  if (!s) discard();
  return s;
}

Status OutputFile::commit() {
  if (fd_ < 0) return file_error(path_, "commit after the file was finished or failed");
  Status result;
  if (direct_) {
    const int target = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC);
    if (target < 0) {
      result = io_error(path_, "cannot open for writing");
    } else {
      char buffer[1 << 16];
      ::lseek(fd_, 0, SEEK_SET);
      ssize_t n;
      while (result && (n = ::read(fd_, buffer, sizeof buffer)) != 0) {
        if (n < 0 && errno == EINTR) continue;
        result = n < 0 ? io_error(path_, "read of the temporary failed") : write_all(target, buffer, static_cast<std::size_t>(n), path_);
      }
      if (::close(target) != 0 && result) result = io_error(path_, "write failed");
    }
  } else {
    // mkstemp creates 0600; give the file the usual permissions (0666 less the umask).
    const mode_t mask = ::umask(0);
    ::umask(mask);
    ::fchmod(fd_, 0666 & ~mask);
    if (::close(fd_) != 0) result = io_error(path_, "write failed");
    fd_ = -1;
    if (result && is_remembered_input(target_)) result = refused_input(path_);  // it may have appeared since
    if (result && std::rename(temp_.c_str(), target_.c_str()) != 0)
      result = io_error(path_, "cannot rename the temporary file onto it");
    if (result) temp_.clear();  // renamed: nothing left to remove
  }
  discard();
  return result;
}

Status write_file_atomically(const std::string& path, std::string_view content) {
  Expected<OutputFile> out = OutputFile::create(path);
  if (!out) return out.error();
  if (Status s = out->write(content); !s) return s;
  return out->commit();
}

// ---------------------------------------------------------------------------------------------
// FileBytes and the read(2) reader

namespace {
std::atomic<void (*)(std::size_t)> read_hook{nullptr};

char* allocate_bytes(std::size_t capacity) {
  if (capacity >= detail::kHugePage) return static_cast<char*>(detail::allocate_huge(capacity));
  char* p = static_cast<char*>(std::malloc(capacity));
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

void free_bytes(char* p, std::size_t capacity) {
  if (p == nullptr) return;
  if (capacity >= detail::kHugePage) detail::free_huge(p);
  else std::free(p);
}
}  // namespace

void detail::set_read_hook(void (*hook)(std::size_t)) { read_hook = hook; }

FileBytes::FileBytes(FileBytes&& other) noexcept { *this = std::move(other); }

FileBytes& FileBytes::operator=(FileBytes&& other) noexcept {
  if (this == &other) return *this;
  release();
  data_ = std::exchange(other.data_, nullptr);
  size_ = std::exchange(other.size_, 0);
  capacity_ = std::exchange(other.capacity_, 0);
  return *this;
}

FileBytes::~FileBytes() { release(); }

void FileBytes::release() {
  free_bytes(data_, capacity_);
  data_ = nullptr;
  size_ = capacity_ = 0;
}

void FileBytes::reserve(std::size_t capacity) {
  if (capacity <= capacity_) return;
  if (capacity >= detail::kHugePage) capacity = (capacity + detail::kHugePage - 1) / detail::kHugePage * detail::kHugePage;
  char* fresh = allocate_bytes(capacity);
  if (size_ > 0) std::memcpy(fresh, data_, size_);
  free_bytes(data_, capacity_);
  data_ = fresh;
  capacity_ = capacity;
}

Status read_file(const std::string& path, FileBytes& out) {
  out.release();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return file_error(path, std::string("cannot open: ") + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat info {};
  std::size_t expected = 0;  // the size of a regular file when opened; 0 for streams
  const bool regular = ::fstat(fd, &info) == 0 && S_ISREG(info.st_mode);
  if (!regular && S_ISDIR(info.st_mode)) return file_error(path, "is a directory, not a file");
  if (regular) {
    if (inputs().guarded) {
      std::lock_guard<std::mutex> lock(inputs().mutex);
      inputs().files.insert(file_id(info));
    }
    expected = static_cast<std::size_t>(info.st_size);
  }
  // Room for the whole regular file and its '\0' at once; streams grow by doubling. A full buffer is
  // probed with a small read first, so that a file that did not grow is never copied.
  // A regular file's size is checked against the machine's memory before it sizes the buffer.
  const double memory = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE));
  const std::string too_big = "too big to read into memory (" + std::to_string(expected) + " bytes)";
  if (regular && memory > 0 && static_cast<double>(expected) >= memory) return file_error(path, too_big);
  try {
    out.reserve(regular ? expected + 1 : std::size_t(64) << 10);
  } catch (const std::bad_alloc&) {
    return file_error(path, too_big);
  }
  void (*hook)(std::size_t) = read_hook.load();
  for (;;) {
    if (out.size_ + 1 >= out.capacity_) {
      char probe[4096];
      ssize_t n;
      while ((n = ::read(fd, probe, sizeof probe)) < 0 && errno == EINTR) {
      }
      if (n < 0) return file_error(path, std::string("read failed: ") + std::strerror(errno));
      if (n == 0) break;
      out.reserve(std::max(out.capacity_ * 2, out.size_ + static_cast<std::size_t>(n) + 1));
      std::memcpy(out.data_ + out.size_, probe, static_cast<std::size_t>(n));
      out.size_ += static_cast<std::size_t>(n);
      if (hook) hook(out.size_);
      continue;
    }
    const std::size_t room = std::min(out.capacity_ - 1 - out.size_, detail::kReadChunk);
    const ssize_t n = ::read(fd, out.data_ + out.size_, room);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return file_error(path, std::string("read failed: ") + std::strerror(errno));
    if (n == 0) break;
    out.size_ += static_cast<std::size_t>(n);
    if (hook) hook(out.size_);
  }
  out.data_[out.size_] = '\0';
  if (regular && out.size_ < expected) {
    const std::size_t got = out.size_;
    out.release();
    return file_error(path, "shrank while being read (another program truncated or rewrote it): it had " +
                                std::to_string(expected) + " bytes when opened, " + std::to_string(got) +
                                " were left; read it again once it is complete");
  }
  return {};
}

Status read_file(const std::string& path, std::string& out) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return file_error(path, std::string("cannot open: ") + std::strerror(errno));
  out.clear();
  struct stat info {};
  if (::fstat(fileno(f.get()), &info) == 0) {
    if (S_ISDIR(info.st_mode)) return file_error(path, "is a directory, not a file");
    if (S_ISREG(info.st_mode) && inputs().guarded) {
      std::lock_guard<std::mutex> lock(inputs().mutex);
      inputs().files.insert(file_id(info));
    }
    if (S_ISREG(info.st_mode) && info.st_size > 0) out.reserve(static_cast<std::size_t>(info.st_size));
  }
  char buffer[1 << 16];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, f.get())) > 0) out.append(buffer, n);
  if (std::ferror(f.get())) return file_error(path, std::string("read failed: ") + std::strerror(errno));
  return {};
}

}  // namespace base
}  // namespace bvhtok
