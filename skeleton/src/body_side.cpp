#include "bvhtok/skeleton/body_side.hpp"

#include <array>
#include <utility>

namespace bvhtok {
inline namespace skeleton {

namespace {

// Left/right spellings, tried in order; each rule swaps one occurrence.
const std::array<std::pair<const char*, const char*>, 5> kRules = {{
    {"_l_", "_r_"}, {"Left", "Right"}, {"left", "right"}, {"l_", "r_"}, {"_L", "_R"}}};

// The first rule spelling found in `name`: where, how long, and on which side (0 left, 1 right).
struct Spelling {
  std::size_t at = std::string::npos, length = 0;
  int side = -1;
  const char* partner = "";
};
Spelling find_spelling(const std::string& name) {
  for (const auto& [left, right] : kRules) {
    for (int side = 0; side < 2; ++side) {
      const std::string from = side == 0 ? left : right;
      const std::size_t at = name.find(from);
      if (at == std::string::npos) continue;
      // "l_"/"r_" only as a prefix, "_L"/"_R" only as a suffix.
      if (from == "l_" || from == "r_") { if (at != 0) continue; }
      if (from == "_L" || from == "_R") { if (at + from.size() != name.size()) continue; }
      return {at, from.size(), side, side == 0 ? right : left};
    }
  }
  return {};
}

}  // namespace

std::string left_right_partner_name(const std::string& name) {
  const Spelling s = find_spelling(name);
  if (s.side < 0) return "";
  return name.substr(0, s.at) + s.partner + name.substr(s.at + s.length);
}

BodySide body_side_of_name(const std::string& name) {
  const int side = find_spelling(name).side;
  return side == 0 ? BodySide::Left : side == 1 ? BodySide::Right : BodySide::Centre;
}

}  // namespace skeleton
}  // namespace bvhtok
