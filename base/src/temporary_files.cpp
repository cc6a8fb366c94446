#include "bvhtok/base/temporary_files.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <random>
#include <system_error>

namespace bvhtok {
inline namespace base {

namespace {

// The registry is a fixed table so that the signal handler reads it without locks or allocation.
// A slot's state: 0 free, 1 being filled, 2 registered.
constexpr int kSlots = 512;
constexpr std::size_t kPathBytes = 4096;
struct Slot {
  std::atomic<int> state{0};
  bool directory = false;
  char path[kPathBytes] = {};
};
Slot slots[kSlots];

// Removes `name` (relative to the open folder `dir_fd`), recursing into folders; only system calls, so
// it may run in a signal handler. `depth` bounds the recursion (bvhtok's temporaries are shallow).
void remove_entry_at(int dir_fd, const char* name, bool is_directory, int depth) {
  if (!is_directory) {
    if (::unlinkat(dir_fd, name, 0) == 0 || errno != EISDIR) return;
  }
  if (depth > 16) return;
  const int fd = ::openat(dir_fd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOTDIR || errno == ELOOP) ::unlinkat(dir_fd, name, 0);  // a file or a link after all
    return;
  }
  // A few passes: entries removed while the folder is read may make a pass miss some.
  for (int pass = 0; pass < 4; ++pass) {
    ::lseek(fd, 0, SEEK_SET);
    alignas(8) char buffer[4096];
    long n;
    while ((n = ::syscall(SYS_getdents64, fd, buffer, sizeof buffer)) > 0) {
      for (long offset = 0; offset < n;) {
        struct Entry {
          ino64_t inode;
          off64_t next;
          unsigned short length;
          unsigned char type;
          char name[1];
        };
        const Entry* e = reinterpret_cast<const Entry*>(buffer + offset);
        offset += e->length;
        if (std::strcmp(e->name, ".") == 0 || std::strcmp(e->name, "..") == 0) continue;
        remove_entry_at(fd, e->name, e->type == DT_DIR || e->type == DT_UNKNOWN, depth + 1);
      }
    }
    if (::unlinkat(dir_fd, name, AT_REMOVEDIR) == 0 || errno != ENOTEMPTY) break;
  }
  ::close(fd);
}

// Removes a registered folder. Other threads go on running while the handler does (a dataset build's
// writer creating files in it), so the folder is first renamed aside: their paths into it then fail,
// and what is inside can only shrink. The new name keeps the "NAME.tmp-PID-" prefix, so a run killed
// in the middle leaves something the next run's stale sweep recognises.
void remove_registered_folder(const char* path) {
  static constexpr char kSuffix[] = ".removing";
  char aside[kPathBytes + sizeof kSuffix];
  const std::size_t length = std::strlen(path);
  std::memcpy(aside, path, length);
  std::memcpy(aside + length, kSuffix, sizeof kSuffix);
  if (::rename(path, aside) == 0)
    remove_entry_at(AT_FDCWD, aside, true, 0);
  else
    remove_entry_at(AT_FDCWD, path, true, 0);
}

void remove_registered_temporaries() {
  for (Slot& slot : slots) {
    if (slot.state.load(std::memory_order_acquire) != 2) continue;
    if (slot.directory)
      remove_registered_folder(slot.path);
    else
      remove_entry_at(AT_FDCWD, slot.path, false, 0);
  }
}

extern "C" void on_terminating_signal(int signal_number) {
  remove_registered_temporaries();
  ::signal(signal_number, SIG_DFL);
  ::raise(signal_number);
}

bool process_runs(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

}  // namespace

void remove_temporaries_on_signal() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  struct sigaction action {};
  action.sa_handler = on_terminating_signal;
  sigemptyset(&action.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction previous {};
    // A signal the parent told us to ignore (nohup) stays ignored.
    if (::sigaction(s, nullptr, &previous) == 0 && previous.sa_handler == SIG_IGN) continue;
    ::sigaction(s, &action, nullptr);
  }
}

TemporaryRegistration::TemporaryRegistration(const std::string& path, bool directory) {
  if (path.empty() || path.size() >= kPathBytes) return;
  // Absolute, so that a later chdir does not make the handler remove something else.
  std::error_code ec;
  const std::string absolute = std::filesystem::absolute(path, ec).string();
  if (ec || absolute.size() >= kPathBytes) return;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (!slots[i].state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(slots[i].path, absolute.c_str(), absolute.size() + 1);
    slots[i].directory = directory;
    slots[i].state.store(2, std::memory_order_release);
    slot_ = i;
    return;
  }
}

TemporaryRegistration::~TemporaryRegistration() { release(); }

TemporaryRegistration::TemporaryRegistration(TemporaryRegistration&& other) noexcept : slot_(other.slot_) {
  other.slot_ = -1;
}

TemporaryRegistration& TemporaryRegistration::operator=(TemporaryRegistration&& other) noexcept {
  if (this != &other) {
    release();
    slot_ = other.slot_;
    other.slot_ = -1;
  }
  return *this;
}

void TemporaryRegistration::release() {
  if (slot_ < 0) return;
  slots[slot_].state.store(0, std::memory_order_release);
  slot_ = -1;
}

std::string temporary_tag() { return std::to_string(::getpid()) + "-"; }

bool create_temporary(const std::string& prefix, bool directory, CreatedTemporary& out) {
  static constexpr char kLetters[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  thread_local std::mt19937_64 random(std::random_device{}() ^ (static_cast<std::uint64_t>(::getpid()) << 32) ^
                                      static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()));
  const std::string base = prefix + temporary_tag();
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string path = base;
    for (int i = 0; i < 6; ++i) path += kLetters[random() % (sizeof kLetters - 1)];
    TemporaryRegistration registration(path, directory);
    const int fd = directory ? ::mkdir(path.c_str(), 0700)
                             : ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0) {
      const int why = errno;
      registration.release();
      errno = why;
      if (why == EEXIST) continue;
      return false;
    }
    out.path = std::move(path);
    out.fd = directory ? -1 : fd;
    out.registration = std::move(registration);
    return true;
  }
  errno = EEXIST;
  return false;
}

std::vector<std::string> remove_stale_temporaries(const std::string& dir, const std::string& prefix) {
  std::vector<std::string> removed;
  DIR* d = ::opendir(dir.empty() ? "." : dir.c_str());
  if (!d) return removed;
  std::vector<std::string> stale;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    std::size_t i = prefix.size();
    long pid = 0;
    while (i < name.size() && name[i] >= '0' && name[i] <= '9' && pid < (1L << 40)) pid = pid * 10 + (name[i++] - '0');
    if (i == prefix.size() || i >= name.size() || name[i] != '-' || process_runs(pid)) continue;
    stale.push_back(name);
  }
  ::closedir(d);
  for (const std::string& name : stale) {
    const std::string path = (dir.empty() ? std::string() : dir + "/") + name;
    std::error_code ec;
    if (std::filesystem::remove_all(path, ec) > 0 && !ec) removed.push_back(path);
  }
  return removed;
}

}  // namespace base
}  // namespace bvhtok
