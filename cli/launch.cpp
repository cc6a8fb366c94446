#include "launch.hpp"

#include <arpa/inet.h>
#include <csignal>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

namespace bvhtok::cli {

namespace {
std::vector<std::string> command_line;

// A TCP port that is free now (the kernel's choice for port 0).
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 29500;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  int port = 29500;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0)
    port = ntohs(address.sin_port);
  ::close(fd);
  return port;
}

// The command line without --nproc and its value.
std::vector<std::string> without_nproc() {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < command_line.size(); ++i) {
    const std::string& a = command_line[i];
    if (a == "--nproc") {
      ++i;
      continue;
    }
    if (a.rfind("--nproc=", 0) == 0) continue;
    out.push_back(a);
  }
  return out;
}

int exit_code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0); }
}  // namespace

void set_command_line(int argc, char** argv) { command_line.assign(argv, argv + argc); }

void add_launch_options(CLI::App* command, LaunchFlags& flags) {
  command->add_option("--nproc", flags.nproc,
                      "Data-parallel: start this many ranks on this machine (or start each rank yourself with "
                      "WORLD_SIZE, RANK, MASTER_ADDR, MASTER_PORT; see data-spec/distributed.md)")
      ->check(CLI::Range(1, 256));
  command->add_option("--dist-timeout", flags.timeout,
                      "Seconds a rank waits for the others (connecting, each exchange) before it stops with an error "
                      "(default 60)")
      ->check(CLI::PositiveNumber);
}

std::optional<DistributedOptions> this_rank(const LaunchFlags& flags) {
  Expected<DistributedOptions> options = distributed_options_from_environment();
  if (!options) {
    std::cerr << "error: " << options.error().message << '\n';
    return std::nullopt;
  }
  options->timeout_seconds = flags.timeout;
  return *options;
}

std::optional<int> spawn_local_ranks(const LaunchFlags& flags, unsigned threads_each) {
  if (flags.nproc <= 1) return std::nullopt;
  if (const char* world = std::getenv("WORLD_SIZE"); world && std::string(world) != "1") {
    std::cerr << "error: --nproc starts its own ranks; leave it out when WORLD_SIZE is set (WORLD_SIZE=" << world << ")\n";
    return kExitUsage;
  }
  const std::string port = std::getenv("MASTER_PORT") ? std::getenv("MASTER_PORT") : std::to_string(free_port());
  const std::vector<std::string> args = without_nproc();
  std::vector<pid_t> ranks;
  for (int rank = 0; rank < flags.nproc; ++rank) {
    const pid_t pid = ::fork();
    if (pid < 0) {
      std::perror("bvhtok: fork");
      for (pid_t p : ranks) ::kill(p, SIGTERM);
      return kExitInputError;
    }
    if (pid == 0) {
      ::setenv("WORLD_SIZE", std::to_string(flags.nproc).c_str(), 1);
      ::setenv("RANK", std::to_string(rank).c_str(), 1);
      ::setenv("LOCAL_RANK", std::to_string(rank).c_str(), 1);
      ::setenv("LOCAL_WORLD_SIZE", std::to_string(flags.nproc).c_str(), 1);
      ::setenv("MASTER_ADDR", "127.0.0.1", 0);
      ::setenv("MASTER_PORT", port.c_str(), 1);
      std::vector<char*> argv;
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv("/proc/self/exe", argv.data());
      std::perror("bvhtok: exec");
      ::_exit(kExitInputError);
    }
    ranks.push_back(pid);
  }
  std::fprintf(stderr, "started %d ranks on 127.0.0.1:%s, %u compute thread%s each\n", flags.nproc, port.c_str(), threads_each,
               threads_each == 1 ? "" : "s");
  int result = kExitOk, running = flags.nproc;
  std::optional<std::chrono::steady_clock::time_point> failed_at;
  while (running > 0) {
    int status = 0;
    const pid_t done = ::waitpid(-1, &status, failed_at ? WNOHANG : 0);
    if (done > 0) {
      --running;
      const int code = exit_code(status);
      if (code != kExitOk && result == kExitOk) {
        result = code;
        failed_at = std::chrono::steady_clock::now();
        for (std::size_t r = 0; r < ranks.size(); ++r)
          if (ranks[r] == done) std::fprintf(stderr, "rank %zu exited with code %d; the other ranks stop\n", r, code);
      }
      continue;
    }
    if (done < 0) break;
    // A rank failed: the others notice at their next exchange; past the timeout they are stopped.
    if (std::chrono::steady_clock::now() - *failed_at > std::chrono::duration<double>(flags.timeout + 5)) {
      for (pid_t p : ranks) ::kill(p, SIGTERM);
      failed_at = std::chrono::steady_clock::now() + std::chrono::hours(1);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return result;
}

}  // namespace bvhtok::cli
