// Reading input files, and writing output files so that nothing is ever lost:
// - a failure never leaves a half-written file: the content goes to a temporary file beside the target
//   (".NAME.tmp-PID-XXXXXX", removed on failure and on SIGINT/SIGTERM, see temporary_files.hpp), which
//   is renamed over the target only when complete;
// - an output never replaces an input of the same run: once guard_inputs() is on (the bvhtok program
//   turns it on for every command), every file read through this module is remembered, and writing
//   onto one (by its path, a link to it, or another name of it) is refused;
// - a device or a pipe (`-o /dev/stdout`, a FIFO) is written into, never replaced by a regular file;
//   a symbolic link is followed (the file it names is replaced; the link stays).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/base/temporary_files.hpp"

namespace bvhtok {
inline namespace base {

/// From now on, remembers every file read (read_file, remember_input) as an input of this run, and
/// refuses outputs onto them. Off by default, so that a program that reads a file and later saves a
/// new version of it on purpose may; the bvhtok program turns it on, since a command never means to.
void guard_inputs();

/// Reads a whole file into `out`; the error names the file and the reason (errno text). With
/// guard_inputs() on, the file is remembered as an input of this run (see remember_input).
Status read_file(const std::string& path, std::string& out);

/// The whole content of a file, as read by read_file_bytes: size() bytes followed by a '\0' (not
/// counted). A big file (2 MiB and more) lies on 2 MiB transparent huge pages (see large_buffer.hpp), so
/// that filling it costs one page fault per 2 MiB instead of one per 4 KiB. Move-only; empty by default.
class FileBytes {
 public:
  FileBytes() = default;
  FileBytes(FileBytes&& other) noexcept;
  FileBytes& operator=(FileBytes&& other) noexcept;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  ~FileBytes();

  /// The bytes (valid while this object lives and is not moved from).
  std::string_view view() const { return {data_ ? data_ : "", size_}; }
  const char* data() const { return data_ ? data_ : ""; }
  /// Number of bytes read.
  std::size_t size() const { return size_; }

 private:
  friend Status read_file(const std::string& path, FileBytes& out);
  void release();
  void reserve(std::size_t capacity);  // keeps the bytes; capacity counts the '\0'

  char* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;  // bytes allocated; huge-page allocation when >= 2 MiB
};

/// Reads a whole file into `out`, with the same errors and guard_inputs() bookkeeping as the
/// std::string overload, but without its costs: read(2) straight into a buffer on huge pages (no
/// stdio copy, no per-4-KiB first-touch faults). Never maps the file, so a file that another program
/// truncates while it is read cannot raise SIGBUS: a regular file that ends before the size it had
/// when opened is an error naming the file ("shrank while being read"). Pipes, FIFOs, devices and
/// files that grow are read to their end.
Status read_file(const std::string& path, FileBytes& out);

namespace detail {
/// Testing only: the bytes one read(2) call asks for (1 MiB), and a function called after each
/// successful read(2) with the bytes read so far (nullptr: none; not thread-safe to change while
/// a read runs).
constexpr std::size_t kReadChunk = std::size_t(1) << 20;
void set_read_hook(void (*hook)(std::size_t bytes_so_far));
}  // namespace detail

/// With guard_inputs() on, remembers the file at `path` (when it exists) as an input of this run: later
/// outputs onto it are refused. Readers that open files themselves (libsndfile, streams) call it.
void remember_input(const std::string& path);

/// True when `path` names (possibly through a link or another hard link) a file remembered as an input.
bool is_remembered_input(const std::string& path);

/// Checks, before any work, that `output` can be written as a file: it is not a folder, it is not one
/// of `inputs` (the same file under any name) nor a remembered input, and its folder exists and is
/// writable (devices and pipes are always allowed). An empty `output` passes.
Status check_output_path(const std::string& output, const std::vector<std::string>& inputs = {});

/// An output file being written: the bytes go to a temporary file and reach the target only in
/// commit(); destroying an uncommitted OutputFile removes the temporary, leaving the target untouched.
class OutputFile {
 public:
  /// Starts writing `path`: refuses folders and remembered inputs, and removes temporaries of `path`
  /// left by killed runs (with a notice, see notice.hpp).
  static Expected<OutputFile> create(const std::string& path);

  OutputFile(OutputFile&& other) noexcept;
  OutputFile& operator=(OutputFile&& other) noexcept;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile();

  /// Appends `bytes`.
  Status write(std::string_view bytes);
  /// Overwrites bytes already written, starting at byte `offset` (a header whose sizes are known last).
  Status write_at(std::size_t offset, std::string_view bytes);
  /// Moves the complete content onto the target (rename; for a device or pipe, a copy into it).
  Status commit();
  /// The target path as given.
  const std::string& path() const { return path_; }

 private:
  OutputFile() = default;
  void discard();

  std::string path_;      // as given, for messages
  std::string target_;    // the file replaced: `path_` with links resolved
  std::string temp_;      // the temporary being written
  bool direct_ = false;   // the target is a device or pipe: copy into it on commit
  int fd_ = -1;
  TemporaryRegistration registration_;
};

/// Writes `content` to `path` through an OutputFile. On failure the target is untouched, no temporary
/// is left, and the error names the path and the reason.
Status write_file_atomically(const std::string& path, std::string_view content);

}  // namespace base
}  // namespace bvhtok
