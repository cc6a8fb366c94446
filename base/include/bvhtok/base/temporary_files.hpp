// Temporary files and folders that must not outlive the run that made them. Every temporary bvhtok
// writes (".NAME.tmp-PID-XXXXXX" beside an output file, "NAME.tmp-PID-XXXXXX" beside an output folder)
// is registered here while it exists: when SIGINT, SIGTERM or SIGHUP ends the process, the handler
// removes every registered path before the process dies of the signal (exit status 128 + signal).
// The PID in the name lets a later run recognise the temporaries of a run that was killed outright
// (SIGKILL, power loss) and remove them, with a note.
#pragma once

#include <string>
#include <vector>

namespace bvhtok {
inline namespace base {

/// Installs the SIGINT/SIGTERM/SIGHUP handlers that remove the registered temporaries and then end
/// the process by the same signal. Call once, early in main(); idempotent.
void remove_temporaries_on_signal();

/// A path registered for removal on a terminating signal while this object lives. Destruction (or
/// release()) only unregisters it: removing the path in normal operation is the owner's job.
class TemporaryRegistration {
 public:
  TemporaryRegistration() = default;
  /// Registers `path` (a file, or a folder removed with everything in it when `directory`).
  TemporaryRegistration(const std::string& path, bool directory);
  ~TemporaryRegistration();
  TemporaryRegistration(TemporaryRegistration&& other) noexcept;
  TemporaryRegistration& operator=(TemporaryRegistration&& other) noexcept;
  TemporaryRegistration(const TemporaryRegistration&) = delete;
  TemporaryRegistration& operator=(const TemporaryRegistration&) = delete;

  /// Stops watching the path (it was renamed into place or removed).
  void release();

 private:
  int slot_ = -1;
};

/// "PID-": the part of a temporary's name after ".tmp-" that identifies this process.
std::string temporary_tag();

/// A temporary made by create_temporary: its path, its descriptor (a file's, open for writing; -1 for
/// a folder) and its registration.
struct CreatedTemporary {
  std::string path;
  int fd = -1;
  TemporaryRegistration registration;
};

/// Creates `prefix` + temporary_tag() + six random letters or digits: a folder (mode 0700) when
/// `directory`, else a file opened for writing (mode 0600, close-on-exec). The name is registered
/// before it is created, so a terminating signal at any moment finds the temporary registered (one
/// arriving in between finds nothing there yet). False, with errno set, when it cannot be created.
bool create_temporary(const std::string& prefix, bool directory, CreatedTemporary& out);

/// Removes the entries of folder `dir` named `prefix` + "PID-" + anything whose process PID no longer
/// runs (temporaries of a killed run), folders with everything in them; returns the paths removed.
std::vector<std::string> remove_stale_temporaries(const std::string& dir, const std::string& prefix);

}  // namespace base
}  // namespace bvhtok
