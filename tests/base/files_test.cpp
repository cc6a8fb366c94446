// Output files: temporaries, inputs never replaced, devices/pipes/links, stale temporaries, signals.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "bvhtok/base/files.hpp"
#include "bvhtok/base/notice.hpp"
#include "bvhtok/base/temporary_files.hpp"

namespace fs = std::filesystem;
using namespace bvhtok;

namespace {
struct ScratchFolder {
  fs::path path;
  ScratchFolder() {
    std::string pattern = (fs::temp_directory_path() / "bvhtok-files-test-XXXXXX").string();
    REQUIRE(::mkdtemp(pattern.data()) != nullptr);
    path = pattern;
  }
  ~ScratchFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void put(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// Names in `dir` that look like temporaries.
int temporaries_in(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().find(".tmp-") != std::string::npos;
  return n;
}
}  // namespace

TEST_CASE("an output file appears only when committed, with no temporary left either way") {
  ScratchFolder dir;
  const std::string target = dir / "out.txt";
  {
    Expected<OutputFile> out = OutputFile::create(target);
    REQUIRE(out);
    REQUIRE(out->write("hello"));
    CHECK(temporaries_in(dir.path) == 1);
    CHECK_FALSE(fs::exists(target));
  }  // dropped without commit
  CHECK_FALSE(fs::exists(target));
  CHECK(temporaries_in(dir.path) == 0);
  Expected<OutputFile> out = OutputFile::create(target);
  REQUIRE(out);
  REQUIRE(out->write("hello world"));
  REQUIRE(out->write_at(0, "HELLO"));
  REQUIRE(out->commit());
  CHECK(slurp(target) == "HELLO world");
  CHECK(temporaries_in(dir.path) == 0);
}

TEST_CASE("without guard_inputs a file that was read may be saved again (a library's choice)") {
  ScratchFolder dir;
  const std::string file = dir / "settings.yaml";
  put(file, "v1");
  std::string text;
  REQUIRE(read_file(file, text));
  REQUIRE(write_file_atomically(file, "v2"));
  CHECK(slurp(file) == "v2");
}

TEST_CASE("with guard_inputs a file that was read is never replaced, under any of its names") {
  guard_inputs();  // from here on, for the rest of this test process
  ScratchFolder dir;
  const std::string input = dir / "take.bvh";
  put(input, "original");
  std::string text;
  REQUIRE(read_file(input, text));
  fs::create_symlink(input, dir / "link.bvh");
  fs::create_hard_link(input, dir / "hard.bvh");
  for (const std::string& name : {input, dir / "link.bvh", dir / "hard.bvh"}) {
    CAPTURE(name);
    const Status s = write_file_atomically(name, "replaced");
    REQUIRE_FALSE(s);
    CHECK(s.error().message.find("is an input of this command") != std::string::npos);
    CHECK_FALSE(check_output_path(name));
  }
  CHECK(slurp(input) == "original");
  CHECK(fs::is_symlink(dir / "link.bvh"));
  CHECK(temporaries_in(dir.path) == 0);
}

TEST_CASE("check_output_path refuses inputs, folders and missing folders before any work") {
  ScratchFolder dir;
  const std::string a = dir / "a.bvh";
  put(a, "x");
  CHECK_FALSE(check_output_path(a, {a}));
  CHECK_FALSE(check_output_path(dir / "b.bvh", {dir / "b.bvh"}));  // not there yet, same path
  CHECK_FALSE(check_output_path(dir.path.string()));                 // a folder
  const Status missing = check_output_path(dir / "no/such/folder.model");
  REQUIRE_FALSE(missing);
  CHECK(missing.error().message.find("cannot write into") != std::string::npos);
  CHECK_FALSE(check_output_path(a + "/below-a-file.model"));
  CHECK(check_output_path(dir / "new.bvh", {a}));
  CHECK(check_output_path(""));
}

TEST_CASE("a symbolic link to an output is followed: the file is replaced, the link stays") {
  ScratchFolder dir;
  put(dir / "real.txt", "old");
  fs::create_symlink(dir / "real.txt", dir / "link.txt");
  REQUIRE(write_file_atomically(dir / "link.txt", "new"));
  CHECK(fs::is_symlink(dir / "link.txt"));
  CHECK(slurp(dir / "real.txt") == "new");
}

TEST_CASE("a FIFO is written into, not replaced") {
  ScratchFolder dir;
  const std::string fifo = dir / "pipe";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  std::string received;
  std::thread reader([&] { received = slurp(fifo); });
  const Status s = write_file_atomically(fifo, "through the pipe");
  reader.join();
  REQUIRE(s);
  CHECK(received == "through the pipe");
  struct stat info {};
  REQUIRE(::stat(fifo.c_str(), &info) == 0);
  CHECK(S_ISFIFO(info.st_mode));
}

TEST_CASE("a character device is written into, not replaced") {
  // A private null device where we may make one (root); otherwise /dev/null itself, which a non-root
  // process could not replace anyway.
  ScratchFolder dir;
  std::string device = dir / "null";
  if (::mknod(device.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) device = "/dev/null";
  struct stat before {};
  REQUIRE(::stat(device.c_str(), &before) == 0);
  REQUIRE(S_ISCHR(before.st_mode));
  REQUIRE(write_file_atomically(device, "discarded"));
  struct stat after {};
  REQUIRE(::stat(device.c_str(), &after) == 0);
  CHECK(S_ISCHR(after.st_mode));
  CHECK(after.st_rdev == before.st_rdev);
  CHECK(temporaries_in(dir.path) == 0);
}

TEST_CASE("temporaries of a killed run are removed by the next write, with a note; a live run's are kept") {
  ScratchFolder dir;
  const std::string dead = dir / ".out.txt.tmp-2147483646-abcdef";  // no such process
  const std::string alive = dir / (".out.txt.tmp-" + temporary_tag() + "ghijkl");
  put(dead, "left by SIGKILL");
  put(alive, "ours");
  std::string notes;
  set_notice_handler([&](const std::string& text) { notes += text + "\n"; });
  REQUIRE(write_file_atomically(dir / "out.txt", "x"));
  set_notice_handler({});
  CHECK_FALSE(fs::exists(dead));
  CHECK(fs::exists(alive));
  CHECK(notes.find("removed " + dead) != std::string::npos);
}

TEST_CASE("SIGINT and SIGTERM remove the registered temporaries and end the process by the signal") {
  for (int signal_number : {SIGINT, SIGTERM}) {
    CAPTURE(signal_number);
    ScratchFolder dir;
    const std::string file = dir / ".x.tmp-1";
    const std::string folder = dir / "ds.tmp-1";
    put(file, "half");
    fs::create_directories(folder + "/skeletons");
    put(folder + "/skeletons/a.bvh", "x");
    put(folder + "/windows.npy", "y");
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      remove_temporaries_on_signal();
      TemporaryRegistration f(file, false), d(folder, true);
      ::raise(signal_number);
      ::_exit(0);  // not reached
    }
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    CHECK(WIFSIGNALED(status));
    CHECK(WTERMSIG(status) == signal_number);
    CHECK_FALSE(fs::exists(file));
    CHECK_FALSE(fs::exists(folder));
  }
}

TEST_CASE("a registered folder that other threads keep writing into is removed on a signal") {
  // A dataset build's writer goes on creating files in its temporary folder while the signal handler
  // removes it: the handler must win, whichever thread the signal reaches.
  for (int round = 0; round < 5; ++round) {
    CAPTURE(round);
    ScratchFolder dir;
    const std::string folder = dir / "ds.tmp-1";
    fs::create_directories(folder);
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      remove_temporaries_on_signal();
      TemporaryRegistration d(folder, true);
      std::atomic<long> written{0};
      std::vector<std::thread> writers;
      for (int w = 0; w < 2; ++w)
        writers.emplace_back([&, w] {
          for (long i = 0;; ++i) {
            const std::string name = folder + "/w" + std::to_string(w) + "-" + std::to_string(i);
            const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
            if (fd >= 0) ::close(fd), ++written;
            if (i % 64 == 0) ::mkdir((name + ".d").c_str(), 0755);
          }
        });
      while (written.load() < 2000) std::this_thread::yield();
      ::raise(SIGTERM);  // handled on this thread while the writers run on
      ::_exit(0);        // not reached
    }
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    CHECK(WIFSIGNALED(status));
    CHECK(WTERMSIG(status) == SIGTERM);
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(dir.path)) left.push_back(e.path().filename().string());
    CHECK_MESSAGE(left.empty(), "left: " << (left.empty() ? "" : left.front()));
  }
}

TEST_CASE("create_temporary makes a registered file or folder under a fresh name, or says why not") {
  ScratchFolder dir;
  const std::string prefix = dir / "out.tmp-";
  std::set<std::string> names;
  for (int i = 0; i < 50; ++i) {
    CreatedTemporary file;
    REQUIRE(create_temporary(prefix, false, file));
    CHECK(file.fd >= 0);
    CHECK(file.path.rfind(prefix + temporary_tag(), 0) == 0);
    CHECK(file.path.size() == prefix.size() + temporary_tag().size() + 6);
    CHECK(::write(file.fd, "x", 1) == 1);
    ::close(file.fd);
    names.insert(file.path);
  }
  CHECK(names.size() == 50);
  CreatedTemporary folder;
  REQUIRE(create_temporary(prefix, true, folder));
  CHECK(folder.fd == -1);
  CHECK(fs::is_directory(folder.path));
  CreatedTemporary missing;
  errno = 0;
  CHECK_FALSE(create_temporary(dir / "no-such-folder/out.tmp-", false, missing));
  CHECK(errno == ENOENT);
  CHECK(missing.path.empty());

  // Registered: a signal removes both kinds.
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    remove_temporaries_on_signal();
    CreatedTemporary f, d;
    if (!create_temporary(prefix, false, f) || !create_temporary(prefix, true, d)) ::_exit(3);
    std::ofstream(d.path + "/inside") << "y";
    ::raise(SIGTERM);
    ::_exit(0);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  CHECK(WIFSIGNALED(status));
  int left = 0;
  for (const auto& e : fs::directory_iterator(dir.path)) left += e.path().string().find(std::to_string(child) + "-") != std::string::npos;
  CHECK(left == 0);
}

TEST_CASE("a released registration is not removed on a signal") {
  ScratchFolder dir;
  const std::string file = dir / "kept.txt";
  put(file, "done");
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    remove_temporaries_on_signal();
    TemporaryRegistration r(file, false);
    r.release();
    ::raise(SIGTERM);
    ::_exit(0);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  CHECK(WIFSIGNALED(status));
  CHECK(fs::exists(file));
}
