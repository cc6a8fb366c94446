#include "bvhtok/base/files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

namespace bvhtok {
inline namespace base {

namespace {
Error io_error(const std::string& path, const char* what) {
  return file_error(path, std::string(what) + ": " + std::strerror(errno));
}
}  // namespace

Status write_file_atomically(const std::string& path, std::string_view content) {
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  if (name.empty()) return file_error(path, "output path names a directory, not a file");
  std::string temp = dir + "." + name + ".tmp-XXXXXX";
  std::vector<char> buffer(temp.begin(), temp.end());
  buffer.push_back('\0');
  const int fd = mkstemp(buffer.data());
  if (fd < 0) return io_error(path, "cannot create a temporary file beside it");
  temp.assign(buffer.data());
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      Error e = io_error(path, "write failed");
      ::close(fd);
      ::unlink(temp.c_str());
      return e;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  // mkstemp creates 0600; give the file the usual permissions (0666 less the umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  if (::close(fd) != 0) {
    Error e = io_error(path, "write failed");
    ::unlink(temp.c_str());
    return e;
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    Error e = io_error(path, "cannot rename the temporary file onto it");
    ::unlink(temp.c_str());
    return e;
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
