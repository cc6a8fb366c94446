// `bvhtok info FILE...`: what a BVH file holds.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <vector>

#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/rotation.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

namespace {

struct InfoOptions {
  std::vector<std::string> files;
  bool strict = false;
  bool joints = true;
};

std::string channel_list(const Joint& joint) {
  std::string out;
  for (Channel c : joint.channels) {
    if (!out.empty()) out += ' ';
    const std::string_view name = channel_name(c);
    out += name.substr(0, 1);
    out += is_rotation(c) ? "rot" : "pos";
  }
  return out.empty() ? "-" : out;
}

std::string rotation_order(const Joint& joint) {
  std::string order;
  for (Channel c : joint.rotation_channels()) order += "XYZ"[axis_of(c)];
  return order.empty() ? "none" : order;
}

void print_info(const std::string& path, const Bvh& bvh, bool per_joint) {
  const Skeleton& s = bvh.skeleton;
  std::map<std::string, int> orders;
  int with_positions = 0;
  std::string roots;
  for (const Joint& j : s.nodes()) {
    if (j.end_site) continue;
    ++orders[rotation_order(j)];
    with_positions += j.has_position_channels() ? 1 : 0;
    if (j.parent < 0) roots += (roots.empty() ? "" : ", ") + j.name;
  }
  std::printf("file:        %s\n", path.c_str());
  std::printf("joints:      %d (+%d End Sites), root %s\n", s.joint_count(), s.size() - s.joint_count(), roots.c_str());
  std::printf("channels:    %d per frame; %d joints with position channels\n", s.channel_count(), with_positions);
  std::string order_text;
  for (const auto& [order, count] : orders) order_text += (order_text.empty() ? "" : ", ") + order + " x" + std::to_string(count);
  std::printf("rotations:   %s\n", order_text.c_str());
  std::printf("frames:      %d\n", bvh.frames);
  std::printf("frame time:  %s s (%.6g fps)\n", bvh.frame_time_text.c_str(), bvh.nominal_fps());
  std::printf("duration:    %.3f s\n", bvh.frames > 0 ? bvh.frames / bvh.nominal_fps() : 0.0);
  if (!per_joint) return;
  // Every channel's range in one pass over the frames, in memory order (one column at a time would
  // stride a whole row per value).
  const std::size_t channels = static_cast<std::size_t>(s.channel_count());
  std::vector<double> lo(channels, std::numeric_limits<double>::infinity()), hi(channels, -lo.front());
  for (int f = 0; f < bvh.frames; ++f) {
    const double* row = bvh.frame(f);
    for (std::size_t c = 0; c < channels; ++c) {
      lo[c] = std::min(lo[c], row[c]);
      hi[c] = std::max(hi[c], row[c]);
    }
  }
  std::printf("\n%-24s %-34s %s\n", "joint", "channels", "rotation range over the clip, degrees (min..max)");
  for (int n = 0; n < s.size(); ++n) {
    const Joint& j = s.node(n);
    if (j.end_site) continue;
    std::string ranges;
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      if (!is_rotation(j.channels[c])) continue;
      const std::size_t k = static_cast<std::size_t>(j.first_channel) + c;
      char text[64];
      if (bvh.frames > 0) std::snprintf(text, sizeof text, "%c %.1f..%.1f", "XYZ"[axis_of(j.channels[c])], lo[k], hi[k]);
      else std::snprintf(text, sizeof text, "%c -", "XYZ"[axis_of(j.channels[c])]);
      ranges += (ranges.empty() ? "" : "  ") + std::string(text);
    }
    std::printf("%-24s %-34s %s\n", j.name.c_str(), channel_list(j).c_str(), ranges.c_str());
  }
}

}  // namespace

void add_info_command(CLI::App& app, Runner& run) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Summarise BVH files: joints, channels, frames, rate, duration, "
                                             "and the rotation range of every joint.");
  cmd->footer("Example:\n  bvhtok info take.bvh\n  bvhtok info --summary takes/*.bvh");
  cmd->add_option("files", options->files, "BVH files to describe")->required()->check(kInputFile);
  cmd->add_flag("--strict", options->strict, "Treat a 'Frames:' count that disagrees with the data rows as an error");
  cmd->add_flag("!--summary", options->joints, "Leave out the per-joint table");
  cmd->callback([&run, options] {
    run = [options] {
      int status = kExitOk;
      for (std::size_t i = 0; i < options->files.size(); ++i) {
        BvhReadOptions read;
        read.strict = options->strict;
        read.on_warning = [](const Error& w) { std::cerr << w.to_string("warning") << '\n'; };
        Expected<Bvh> bvh = read_bvh(options->files[i], read);
        if (!bvh) {
          std::cerr << bvh.error().to_string() << '\n';
          status = kExitInputError;
          continue;
        }
        if (i > 0) std::printf("\n");
        print_info(options->files[i], *bvh, options->joints);
      }
      return status;
    };
  });
}

}  // namespace bvhtok::cli
