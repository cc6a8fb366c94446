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

/// Removes the entries of folder `dir` named `prefix` + "PID-" + anything whose process PID no longer
/// runs (temporaries of a killed run), folders with everything in them; returns the paths removed.
std::vector<std::string> remove_stale_temporaries(const std::string& dir, const std::string& prefix);

}  // namespace base
}  // namespace bvhtok
