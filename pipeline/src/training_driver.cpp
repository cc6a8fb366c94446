#include "training_driver.hpp"

#include <vector>

namespace bvhtok {
inline namespace pipeline {

namespace {
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}
std::size_t indent_of(const std::string& line) { return line.find_first_not_of(' ') == std::string::npos ? line.size() : line.find_first_not_of(' '); }

// Line i with the keys of the block lines above it: "vq.codebook_size: 64" for "  codebook_size: 64"
// under "vq:".
std::string with_parent_keys(const std::vector<std::string>& lines, std::size_t i) {
  std::string text = lines[i].substr(indent_of(lines[i]));
  std::size_t indent = indent_of(lines[i]);
  for (std::size_t j = i; j-- > 0 && indent > 0;) {
    if (indent_of(lines[j]) >= indent) continue;
    indent = indent_of(lines[j]);
    const std::string parent = lines[j].substr(indent);
    text = parent.substr(0, parent.find(':')) + "." + text;
  }
  return text;
}

std::string quoted_or_nothing(const std::vector<std::string>& lines, std::size_t i) {
  return i < lines.size() ? "`" + with_parent_keys(lines, i) + "`" : "nothing";
}
}  // namespace

std::string first_config_difference(const std::string& given, const std::string& stored) {
  const std::vector<std::string> a = lines_of(given), b = lines_of(stored);
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  return quoted_or_nothing(a, i) + " where the checkpoint has " + quoted_or_nothing(b, i);
}

}  // namespace pipeline
}  // namespace bvhtok
