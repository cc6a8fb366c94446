// read_file into FileBytes (read(2) onto huge pages), against the plain std::string reader: the same
// bytes and the same parse on every test file; a file truncated while it is read is an error naming
// it (never a SIGBUS); FIFOs, devices and growing files still read; inputs are still remembered.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"

namespace fs = std::filesystem;
using namespace bvhtok;

namespace {

struct Scratch {
  fs::path path;
  Scratch() {
    std::string pattern = (fs::temp_directory_path() / "bvhtok-input-test-XXXXXX").string();
    REQUIRE(::mkdtemp(pattern.data()) != nullptr);
    path = pattern;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

void put(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  REQUIRE(out.good());
}

// Deterministic bytes of `size`, lines of digits (so that a prefix is easy to check).
std::string pattern_bytes(std::size_t size) {
  std::string s(size, '\0');
  for (std::size_t i = 0; i < size; ++i) s[i] = (i % 64 == 63) ? '\n' : static_cast<char>('0' + (i * 7 + i / 64) % 10);
  return s;
}

// Every regular file under the folders the tests read motion from.
std::vector<fs::path> test_files() {
  std::vector<fs::path> files;
  for (const char* root : {BVHTOK_SHARED_DATA, BVHTOK_TEST_CORPUS, BVHTOK_TEST_DATA}) {
    REQUIRE_MESSAGE(fs::is_directory(root), "missing test folder " << root);
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(root))
      if (e.is_regular_file()) files.push_back(e.path());
  }
  return files;
}

bool is_bvh(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".bvh";
}

std::string outcome(const Expected<Bvh>& bvh) {
  if (!bvh) return "error: " + bvh.error().to_string();
  std::string bits(reinterpret_cast<const char*>(bvh->values.data()), bvh->values.size() * sizeof(double));
  return format_bvh(*bvh) + "\n#frames " + std::to_string(bvh->frames) + "\n#values " + bits;
}

// The deterministic truncation: after the first read(2), the file is cut to `cut_to` bytes.
std::string g_cut_path;
std::size_t g_cut_to = 0;
int g_hook_calls = 0;
void cut_after_first_read(std::size_t) {
  if (g_hook_calls++ == 0) REQUIRE(::truncate(g_cut_path.c_str(), static_cast<off_t>(g_cut_to)) == 0);
}
void grow_after_first_read(std::size_t) {
  if (g_hook_calls++ == 0) {
    std::ofstream out(g_cut_path, std::ios::binary | std::ios::app);
    out << "appended while read\n";
  }
}
struct HookGuard {
  explicit HookGuard(void (*hook)(std::size_t)) {
    g_hook_calls = 0;
    detail::set_read_hook(hook);
  }
  ~HookGuard() { detail::set_read_hook(nullptr); }
};

}  // namespace

TEST_CASE("read_file into FileBytes gives the plain reader's bytes, and read_bvh its parse, on every test file") {
  const std::vector<fs::path> files = test_files();
  REQUIRE(files.size() > 50);
  int bvh_files = 0;
  for (const fs::path& p : files) {
    CAPTURE(p.string());
    std::string plain;
    REQUIRE(read_file(p.string(), plain));
    FileBytes bytes;
    REQUIRE(read_file(p.string(), bytes));
    REQUIRE(bytes.size() == plain.size());
    CHECK(bytes.view() == plain);
    CHECK(bytes.data()[bytes.size()] == '\0');
    if (!is_bvh(p)) continue;
    ++bvh_files;
    CHECK(outcome(read_bvh(p.string())) == outcome(parse_bvh(plain, p.string())));
  }
  CHECK(bvh_files >= 8 + 40);  // ../shared/data's 8 and the corpus's
}

TEST_CASE("FileBytes: big files (huge-page buffers), empty files, /dev/null, folders and missing files") {
  Scratch dir;
  for (std::size_t size : {std::size_t(0), std::size_t(1), std::size_t(4095), std::size_t(2) << 20,
                           (std::size_t(2) << 20) - 1, std::size_t(5'000'003)}) {
    CAPTURE(size);
    const std::string file = dir / "f.bin";
    const std::string content = pattern_bytes(size);
    put(file, content);
    FileBytes bytes;
    REQUIRE(read_file(file, bytes));
    CHECK(bytes.view() == content);
    FileBytes moved = std::move(bytes);
    CHECK(moved.view() == content);
    CHECK(bytes.size() == 0);  // NOLINT: a moved-from FileBytes is empty
  }
  FileBytes null;
  REQUIRE(read_file("/dev/null", null));
  CHECK(null.size() == 0);
  FileBytes folder;
  const Status f = read_file(dir.path.string(), folder);
  REQUIRE_FALSE(f);
  CHECK(f.error().message.find("is a directory") != std::string::npos);
  const Status m = read_file(dir / "missing.bvh", folder);
  REQUIRE_FALSE(m);
  CHECK(m.error().file == dir / "missing.bvh");
  CHECK(m.error().message.find("cannot open") != std::string::npos);
}

TEST_CASE("a file truncated between two read(2) calls is an error naming it, never a crash") {
  Scratch dir;
  const std::string file = dir / "shrinking.bvh";
  const std::string content = pattern_bytes(detail::kReadChunk * 3 + 1234);
  for (std::size_t cut : {std::size_t(0), detail::kReadChunk / 2, detail::kReadChunk * 2}) {
    CAPTURE(cut);
    put(file, content);
    g_cut_path = file;
    g_cut_to = cut;
    FileBytes bytes;
    Status s;
    {
      HookGuard hook(cut_after_first_read);
      s = read_file(file, bytes);
    }
    REQUIRE_FALSE(s);
    CHECK(s.error().file == file);
    CHECK(s.error().message.find("shrank while being read") != std::string::npos);
    CHECK(bytes.size() == 0);
    // read_bvh passes the error on.
    put(file, content);
    HookGuard hook(cut_after_first_read);
    const Expected<Bvh> bvh = read_bvh(file);
    REQUIRE_FALSE(bvh);
    CHECK(bvh.error().message.find("shrank while being read") != std::string::npos);
  }
}

TEST_CASE("a file that grows while it is read is read to its new end") {
  Scratch dir;
  const std::string file = dir / "growing.txt";
  const std::string content = pattern_bytes(detail::kReadChunk + 10);
  put(file, content);
  g_cut_path = file;
  FileBytes bytes;
  {
    HookGuard hook(grow_after_first_read);
    REQUIRE(read_file(file, bytes));
  }
  CHECK(bytes.view() == content + "appended while read\n");
}

TEST_CASE("a file truncated and regrown by another thread while it is read again and again: errors or whole reads") {
  Scratch dir;
  const std::string file = dir / "churn.bvh";
  const std::string content = pattern_bytes(std::size_t(6) << 20);
  put(file, content);
  std::atomic<bool> stop{false};
  std::thread churn([&] {
    const int fd = ::open(file.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) return;  // the reads then all succeed; no assertion from this thread
    for (unsigned i = 0; !stop; ++i) {
      // Cut to a varying length, then extend back to the full size (with zeros): the file keeps
      // changing size under the reader.
      const off_t cut = static_cast<off_t>((i * 2654435761u) % content.size());
      if (::ftruncate(fd, cut) != 0) break;
      if (::ftruncate(fd, static_cast<off_t>(content.size())) != 0) break;
    }
    ::close(fd);
  });
  int ok = 0, shrank = 0;
  for (int r = 0; r < 200; ++r) {
    FileBytes bytes;
    const Status s = read_file(file, bytes);
    if (s) {
      ++ok;
      CHECK(bytes.size() <= content.size());
    } else {
      ++shrank;
      CHECK(s.error().message.find("shrank while being read") != std::string::npos);
    }
  }
  stop = true;
  churn.join();
  MESSAGE("whole reads: " << ok << ", shrank while read: " << shrank);
  CHECK(ok + shrank == 200);
}

TEST_CASE("FileBytes reads a FIFO (more than a pipe buffer, and more than a huge page)") {
  Scratch dir;
  const std::string fifo = dir / "stream.bvh";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  for (std::size_t size : {std::size_t(300'000), std::size_t(5) << 20}) {
    CAPTURE(size);
    const std::string content = pattern_bytes(size);
    std::thread writer([&] {
      const int fd = ::open(fifo.c_str(), O_WRONLY | O_CLOEXEC);
      if (fd < 0) return;
      std::size_t done = 0;
      while (done < content.size()) {
        const ssize_t n = ::write(fd, content.data() + done, std::min<std::size_t>(content.size() - done, 100'000));
        if (n <= 0) break;
        done += static_cast<std::size_t>(n);
      }
      ::close(fd);
    });
    FileBytes bytes;
    const Status s = read_file(fifo, bytes);
    writer.join();
    REQUIRE(s);
    CHECK(bytes.view() == content);
  }
}

TEST_CASE("read_bvh of a FIFO parses like the file") {
  Scratch dir;
  const std::string path = BVHTOK_SHARED_DATA "/genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh";
  std::string text;
  REQUIRE(read_file(path, text));
  const std::string fifo = dir / "take.bvh";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  std::thread writer([&] {
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) return;
    const ssize_t n = ::write(fd, text.data(), text.size());
    (void)n;
    ::close(fd);
  });
  const Expected<Bvh> bvh = read_bvh(fifo);
  writer.join();
  REQUIRE(bvh);
  CHECK(format_bvh(*bvh) == format_bvh(*parse_bvh(text, path)));
}

TEST_CASE("with guard_inputs a file read into FileBytes is remembered as an input") {
  guard_inputs();  // process-wide; this file sorts after files_test.cpp, whose unguarded test runs first
  Scratch dir;
  const std::string input = dir / "take.bvh";
  put(input, "HIERARCHY\n");
  FileBytes bytes;
  REQUIRE(read_file(input, bytes));
  CHECK(is_remembered_input(input));
  const Status s = write_file_atomically(input, "replaced");
  REQUIRE_FALSE(s);
  CHECK(s.error().message.find("is an input of this command") != std::string::npos);
}

TEST_CASE("a file larger than the machine's memory is an error naming it, checked before any buffer is sized") {
  const Scratch dir;
  const std::string path = dir / "sparse.bvh";
  const int fd = ::open(path.c_str(), O_CREAT | O_WRONLY | O_TRUNC, 0644);
  REQUIRE(fd >= 0);
  const off_t size = off_t{1} << 40;  // 1 TiB, sparse: no disk space used
  const bool made = ::ftruncate(fd, size) == 0;
  ::close(fd);
  REQUIRE_MESSAGE(made, "this file system cannot hold a sparse 1 TiB file");
  FileBytes bytes;
  const Status read = read_file(path, bytes);
  REQUIRE(!read.ok());
  CHECK(read.error().to_string().find(path) != std::string::npos);
  CHECK(read.error().to_string().find("too big to read into memory") != std::string::npos);
  CHECK(bytes.size() == 0);
  Expected<Bvh> bvh = read_bvh(path);
  REQUIRE(!bvh.ok());
  CHECK(bvh.error().to_string().find("too big") != std::string::npos);
}
