// The subcommands of the bvhtok program. Each `add_*_command` registers its flags and help on `app`
// and stores what to run in `run`; main() runs it after parsing.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/base/error.hpp"
#include "flag_checks.hpp"

namespace bvhtok::cli {

/// Exit codes of every command (documented in `bvhtok --help` and the README).
enum ExitCode : int {
  kExitOk = 0,          ///< everything succeeded
  kExitInputError = 1,  ///< an input file was missing or invalid; the message names file and line
  kExitUsage = 2,       ///< bad command line
  kExitOutputError = 3, ///< an output could not be written (nothing half-written is left)
};

using Runner = std::function<int()>;

/// True for success; or prints the error (file:line:column: error: ...) to stderr and returns false.
/// (See value_or_report for results that carry a value.)
inline bool ok_or_report(const Status& status) {
  if (!status) std::cerr << status.error().to_string() << '\n';
  return status.ok();
}

/// Moves the value of `result` into `out`; or prints its error (file:line:column: error: ...) to
/// stderr and returns false.
template <class T>
bool value_or_report(Expected<T>&& result, T& out) {
  if (!result) {
    std::cerr << result.error().to_string() << '\n';
    return false;
  }
  out = std::move(result).value();
  return true;
}

/// Checks, before any work, that every non-empty path of `outputs` may be written as a file and is
/// none of `inputs` (check_output_path); prints the first error and returns false otherwise (the
/// command then exits kExitOutputError).
inline bool outputs_writable(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs) {
  for (const std::string& output : outputs)
    if (!ok_or_report(check_output_path(output, inputs))) return false;
  return true;
}

/// The file name of `path` without its directories ("a/b/take.bvh" -> "take.bvh"), for captions.
inline std::string base_name(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

/// Reads a --config file into `yaml` (an empty path leaves it empty); prints the error and returns
/// false when it cannot be read.
inline bool read_config_file(const std::string& path, std::string& yaml) {
  return path.empty() || ok_or_report(read_file(path, yaml));
}

/// A training result whose error came from the built-in config parser (`config_name`: "codec config",
/// "prior config"; it knows line and column but not the file) names `config_path` instead.
template <class T>
void name_config_file(Expected<T>& result, const std::string& config_name, const std::string& config_path) {
  if (result || result.error().file != config_name || config_path.empty()) return;
  Error named = result.error();
  named.file = config_path;
  result = named;
}

void add_info_command(CLI::App& app, Runner& run);
void add_convert_command(CLI::App& app, Runner& run);
void add_features_command(CLI::App& app, Runner& run);
void add_export_command(CLI::App& app, Runner& run);
void add_video_command(CLI::App& app, Runner& run);
void add_subsets_command(CLI::App& app, Runner& run);
void add_retarget_command(CLI::App& app, Runner& run);
void add_dataset_command(CLI::App& app, Runner& run);
void add_clean_command(CLI::App& app, Runner& run);
void add_plugins_command(CLI::App& app, Runner& run);
void add_codec_commands(CLI::App& app, Runner& run);
void add_render_command(CLI::App& app, Runner& run);
void add_view_command(CLI::App& app, Runner& run);
void add_eval_command(CLI::App& app, Runner& run);
/// `eval train-fgd`, a subcommand of `eval` (fgd_command.cpp).
void add_fgd_train_command(CLI::App& eval, Runner& run);
void add_prior_commands(CLI::App& app, Runner& run);
void add_generate_command(CLI::App& app, Runner& run);

/// Loads the plugins of BVHTOK_PLUGIN_PATH and `plugins`; prints the error and returns non-zero on failure.
int load_requested_plugins(const std::vector<std::string>& plugins);

}  // namespace bvhtok::cli
