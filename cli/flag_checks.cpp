#include "flag_checks.hpp"

#include <charconv>

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "bvhtok/base/limits.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"

namespace bvhtok::cli {

namespace {
bool refused = false;

enum class Kind { File, Folder, Either };

std::string check_input(const std::string& path, Kind kind) {
  struct stat info {};
  std::string why;
  if (::stat(path.c_str(), &info) != 0 || ::access(path.c_str(), R_OK) != 0)
    why = std::string("cannot open ") + path + ": " + std::strerror(errno);
  else if (kind == Kind::File && S_ISDIR(info.st_mode))
    why = "cannot open " + path + ": is a folder, not a file";
  else if (kind == Kind::Folder && !S_ISDIR(info.st_mode))
    why = "cannot open " + path + ": not a folder";
  if (!why.empty()) refused = true;
  return why;
}

CLI::Validator input_validator(Kind kind, const char* name) {
  return CLI::Validator([kind](std::string& path) { return check_input(path, kind); }, "", name);
}
}  // namespace

const CLI::Validator kInputFile = input_validator(Kind::File, "input file");
const CLI::Validator kInputFolder = input_validator(Kind::Folder, "input folder");
const CLI::Validator kInputPath = input_validator(Kind::Either, "input path");

const CLI::Validator kFrameRate = CLI::Range(kMinFrameRate, kMaxFrameRate, "frame rate");
const CLI::Validator kAudioRate = CLI::Range(kMinAudioRate, kMaxAudioRate, "sample rate");

bool input_was_refused() { return refused; }

std::string joint_preset_list() {
  std::string out;
  for (const std::string& name : joint_subset_preset_names()) out += (out.empty() ? "" : ", ") + name;
  return out;
}

bool parse_size_flag(const std::string& text, int& width, int& height) {
  const std::size_t x = text.find('x');
  if (x == std::string::npos || x == 0 || x > 5 || text.size() - x - 1 == 0 || text.size() - x - 1 > 5) return false;
  const char* end = text.data() + text.size();
  const auto a = std::from_chars(text.data(), text.data() + x, width);
  const auto b = std::from_chars(text.data() + x + 1, end, height);
  return a.ec == std::errc() && a.ptr == text.data() + x && b.ec == std::errc() && b.ptr == end && text[0] != '-' &&
         text[x + 1] != '-';
}

void add_precision_flag(CLI::App* command, std::string& precision, const std::string& what) {
  command->add_option("--precision", precision,
                      "fp32 or bf16: the arithmetic of " + what +
                          ". bf16 (bfloat16 convolutions with float32 sums; weights and codebook statistics stay float32) "
                          "needs a processor with AVX512_BF16 or AMX and is refused elsewhere. Default: the config's precision "
                          "(a model's or prior's own: fp32 unless it was trained in bf16)")
      ->check(CLI::IsMember({"fp32", "bf16"}));
}

std::optional<Precision> precision_flag(const std::string& precision) {
  if (precision.empty()) return std::nullopt;
  return precision == "bf16" ? Precision::BFloat16 : Precision::Float32;
}

}  // namespace bvhtok::cli
