#include "bvhtok/skeleton/bvh_writer.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>

#include "bvhtok/base/files.hpp"

namespace bvhtok {
inline namespace skeleton {

void append_fixed(std::string& out, double value, bool trim) {
  constexpr double scale = 1e6;  // 10^kBvhDecimals
  static_assert(kBvhDecimals == 6, "scale must match kBvhDecimals");
  if (!(std::abs(value) < 9e12)) {  // beyond int64 after scaling (or not finite): slow, exact path
    char buffer[400];
    auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, kBvhDecimals);
    out.append(buffer, ec == std::errc() ? end : buffer);
    return;
  }
  const double scaled = value * scale;
  const std::int64_t rounded = static_cast<std::int64_t>(scaled < 0 ? scaled - 0.5 : scaled + 0.5);
  std::uint64_t magnitude = static_cast<std::uint64_t>(rounded < 0 ? -rounded : rounded);
  char buffer[32];
  char* p = buffer + sizeof buffer;
  for (int d = 0; d < kBvhDecimals; ++d) {
    *--p = static_cast<char>('0' + magnitude % 10);
    magnitude /= 10;
  }
  char* fraction = p;
  *--p = '.';
  do {
    *--p = static_cast<char>('0' + magnitude % 10);
    magnitude /= 10;
  } while (magnitude > 0);
  if (rounded < 0) *--p = '-';
  char* end = buffer + sizeof buffer;
  if (trim) {
    while (end > fraction && end[-1] == '0') --end;
    if (end == fraction) --end;  // drop the '.'
  }
  out.append(p, static_cast<std::size_t>(end - p));
}

namespace {

void indent(std::string& out, int depth) { out.append(static_cast<std::size_t>(depth), '\t'); }

void append_offset(std::string& out, const Joint& joint, int depth) {
  indent(out, depth);
  out += "OFFSET";
  for (int axis = 0; axis < 3; ++axis) {
    out += ' ';
    append_fixed(out, joint.offset[axis], true);
  }
  out += '\n';
}

void append_node(std::string& out, const Skeleton& skeleton, int index, int depth) {
  const Joint& joint = skeleton.node(index);
  indent(out, depth);
  if (joint.end_site) {
    out += "End Site\n";
  } else {
    out += joint.parent < 0 ? "ROOT " : "JOINT ";
    out += joint.name;
    out += '\n';
  }
  indent(out, depth);
  out += "{\n";
  append_offset(out, joint, depth + 1);
  if (!joint.end_site) {
    indent(out, depth + 1);
    out += "CHANNELS ";
    out += std::to_string(joint.channels.size());
    for (Channel c : joint.channels) {
      out += ' ';
      out += channel_name(c);
    }
    out += '\n';
    for (int child : skeleton.children(index)) append_node(out, skeleton, child, depth + 1);
  }
  indent(out, depth);
  out += "}\n";
}

}  // namespace

std::string format_bvh_header(const Bvh& bvh, int frames) {
  const Skeleton& skeleton = bvh.skeleton;
  std::string out;
  out.reserve(4096);
  out += "HIERARCHY\n";
  for (int i = 0; i < skeleton.size(); ++i)
    if (skeleton.node(i).parent < 0) append_node(out, skeleton, i, 0);
  out += "MOTION\nFrames: ";
  out += std::to_string(frames);
  out += "\nFrame Time: ";
  out += bvh.frame_time_text;
  out += '\n';
  return out;
}

void append_bvh_motion(std::string& out, const Bvh& bvh) {
  const int channels = bvh.skeleton.channel_count();
  out.reserve(out.size() + static_cast<std::size_t>(bvh.frames) * static_cast<std::size_t>(channels) * 12);
  for (int f = 0; f < bvh.frames; ++f) {
    const double* row = bvh.frame(f);
    for (int c = 0; c < channels; ++c) {
      if (c > 0) out += ' ';
      append_fixed(out, row[c]);
    }
    out += '\n';
  }
}

std::string format_bvh(const Bvh& bvh) {
  std::string out = format_bvh_header(bvh, bvh.frames);
  append_bvh_motion(out, bvh);
  return out;
}

Status write_bvh(const std::string& path, const Bvh& bvh) { return write_file_atomically(path, format_bvh(bvh)); }

}  // namespace skeleton
}  // namespace bvhtok
