// Validators of the command line: input paths, and the ranges of rates (base/limits.hpp). A missing or
// unreadable input is an input error (exit 1, "cannot open"), not a command-line error: the path
// validators note it for main().
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

#include "bvhtok/plugins/precision.hpp"

namespace bvhtok::cli {

/// An existing, readable file (not a folder).
extern const CLI::Validator kInputFile;
/// An existing, readable folder.
extern const CLI::Validator kInputFolder;
/// An existing, readable file or folder.
extern const CLI::Validator kInputPath;

/// A frame rate in frames per second within kMinFrameRate .. kMaxFrameRate.
extern const CLI::Validator kFrameRate;
/// An audio sample rate in Hz within kMinAudioRate .. kMaxAudioRate.
extern const CLI::Validator kAudioRate;

/// The joint subset presets for help texts: "twh-upper, twh-full, ..., beat-full-fingers".
std::string joint_preset_list();

/// Parses "WxH" (each side 1 to 5 digits, no sign) into width and height; false otherwise.
bool parse_size_flag(const std::string& text, int& width, int& height);

/// Adds --precision (fp32 or bf16) to `command`, stored in `precision`; `what` says what it computes.
void add_precision_flag(CLI::App* command, std::string& precision, const std::string& what);
/// The --precision value; unset when the flag was not given.
std::optional<Precision> precision_flag(const std::string& precision);

/// True once one of the validators above refused a path (main() then exits 1 instead of 2).
bool input_was_refused();

}  // namespace bvhtok::cli
