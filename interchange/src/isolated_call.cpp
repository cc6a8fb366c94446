#include "isolated_call.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <chrono>
#include <cstring>

#if defined(__SANITIZE_ADDRESS__)
#define BVHTOK_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define BVHTOK_UNDER_ASAN 1
#endif
#endif
#ifdef BVHTOK_UNDER_ASAN
#include <sanitizer/common_interface_defs.h>
#endif

namespace bvhtok {
inline namespace interchange {
namespace isolated_internal {

namespace {

void write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

[[noreturn]] void child(const std::function<Expected<std::string>()>& work, int fd, const ChildLimits& limits) {
  // A fault ends the child with its signal, which the parent reports (also where a sanitizer would catch it).
  for (int signal_number : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::signal(signal_number, SIG_DFL);
#ifndef BVHTOK_UNDER_ASAN
  const rlimit memory{limits.address_space_bytes, limits.address_space_bytes};
  ::setrlimit(RLIMIT_AS, &memory);
#else
  (void)limits;
  __sanitizer_set_death_callback(nullptr);  // a sanitizer's end of the child is the child's, not its parent's (a fuzzer's)
#endif
  std::string message;
  try {
    Expected<std::string> result = work();
    message = result ? "V" + result.value() : "E" + result.error().message;
  } catch (const std::exception& e) {  // std::bad_alloc at the memory limit, among others
    message = std::string("E") + e.what();
  } catch (...) {
    message = "Ean exception that is not a std::exception";
  }
  write_all(fd, message.data(), message.size());
  ::close(fd);
  ::_exit(0);
}

// Resident memory of process `pid` in bytes (0 when it cannot be read).
unsigned long long resident_bytes(pid_t pid) {
  std::FILE* statm = std::fopen(("/proc/" + std::to_string(pid) + "/statm").c_str(), "r");
  if (!statm) return 0;
  unsigned long long size = 0, resident = 0;
  const int read = std::fscanf(statm, "%llu %llu", &size, &resident);
  std::fclose(statm);
  return read == 2 ? resident * static_cast<unsigned long long>(::sysconf(_SC_PAGESIZE)) : 0;
}

enum class ChildEnd { Closed, TimedOut, TooMuchMemory };

// Reads everything the child sends until it closes the pipe; meanwhile watches its clock and its resident
// memory (every 50 ms: also where no address-space limit can be set, as under ASan).
ChildEnd read_until_closed(int fd, pid_t pid, std::string& out, const ChildLimits& limits) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(limits.seconds);
  char buffer[65536];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return ChildEnd::TimedOut;
    if (resident_bytes(pid) > limits.address_space_bytes) return ChildEnd::TooMuchMemory;
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 50)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) return ChildEnd::Closed;
    if (ready == 0) continue;
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return ChildEnd::Closed;
    out.append(buffer, static_cast<std::size_t>(n));
  }
}

}  // namespace

Expected<std::string> run_isolated(const std::function<Expected<std::string>()>& work, const std::string& file, const std::string& what,
                                   const ChildLimits& limits) {
  int fds[2];
  if (::pipe(fds) != 0) return file_error(file, "cannot start reading it (pipe: " + std::string(std::strerror(errno)) + ")");
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return file_error(file, "cannot start reading it (fork: " + std::string(std::strerror(errno)) + ")");
  }
  if (pid == 0) {
    ::close(fds[0]);
    child(work, fds[1], limits);
  }
  ::close(fds[1]);
  std::string reply;
  const ChildEnd end = read_until_closed(fds[0], pid, reply, limits);
  ::close(fds[0]);
  if (end != ChildEnd::Closed) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (end == ChildEnd::TimedOut) return file_error(file, what + " did not finish reading it within " + std::to_string(limits.seconds) + " s");
  if (end == ChildEnd::TooMuchMemory)
    return file_error(file, what + " needed more than " + std::to_string(limits.address_space_bytes >> 20) +
                                " MiB of memory reading it: the file is damaged, or too large for this limit");
  if (WIFSIGNALED(status))
    return file_error(file, what + " crashed reading it (signal " + std::to_string(WTERMSIG(status)) + ": " + strsignal(WTERMSIG(status)) +
                                "): the file is damaged, or in a form " + what + " cannot read");
  if (reply.empty()) return file_error(file, what + " stopped reading it without a result (out of memory?)");
  if (reply[0] == 'E') return file_error(file, reply.substr(1));
  return reply.substr(1);
}

}  // namespace isolated_internal
}  // namespace interchange
}  // namespace bvhtok
