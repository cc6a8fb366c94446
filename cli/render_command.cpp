// `bvhtok render IN.bvh [IN2.bvh ...] -o OUT.png|OUT.gif`: stick figures of BVH clips, no Blender.
#include <cstdio>
#include <iostream>
#include <charconv>

#include "bvhtok/preview/render.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

namespace {

struct RenderCommandOptions {
  std::vector<std::string> inputs;
  std::string output;
  std::string view = "front";
  double yaw = 0, pitch = 0;
  int poses = 8;
  std::string size = "320x320";
  int every = 1;
};

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The clips of `inputs`, or the exit code after reporting why not.
int load_clips(const std::vector<std::string>& inputs, std::vector<preview::Clip>& clips) {
  for (const std::string& input : inputs) {
    BvhReadOptions read;
    read.on_warning = [](const Error& e) { std::cerr << e.to_string("warning") << '\n'; };
    Bvh bvh;
    if (!value_or_report(read_bvh(input, read), bvh)) return kExitInputError;
    if (bvh.frames == 0) {
      std::cerr << file_error(input, "the clip has no frames to draw").to_string() << '\n';
      return kExitInputError;
    }
    clips.push_back(preview::make_clip(bvh, base_name(input)));
  }
  return kExitOk;
}

}  // namespace

void add_render_command(CLI::App& app, Runner& run) {
  auto options = std::make_shared<RenderCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Draw BVH clips as stick figures: a contact sheet of poses (.png) or an animation (.gif); "
                "several inputs side by side with one camera. Left side blue, right red, centre grey.");
  cmd->footer(
      "Examples:\n"
      "  bvhtok render take.bvh -o take.png                       # 8 poses, front view\n"
      "  bvhtok render take.bvh -o take.png --view side --poses 12\n"
      "  bvhtok render take.bvh -o take.gif --every 2 --size 240x240\n"
      "  bvhtok render a.bvh b.bvh -o cmp.gif --yaw 30 --pitch 15  # side by side\n"
      "See data-spec/render.md.");
  cmd->add_option("inputs", options->inputs, "BVH files to draw (one column or panel each)")->required();
  cmd->add_option("-o,--output", options->output, "Output file: .png (contact sheet) or .gif (animation)")->required();
  auto* view = cmd->add_option("--view", options->view, "Camera: front, side or top (default front)")
                   ->check(CLI::IsMember({"front", "side", "top"}));
  auto* yaw = cmd->add_option("--yaw", options->yaw, "Camera yaw about +Y, degrees (0: from +Z, 90: from +X)");
  auto* pitch = cmd->add_option("--pitch", options->pitch, "Camera pitch above the horizon, degrees (90: from above)")
                    ->check(CLI::Range(-90.0, 90.0));
  yaw->excludes(view);
  pitch->excludes(view);
  cmd->add_option("--poses", options->poses, "Contact sheet: poses per clip, evenly spaced (default 8)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--size", options->size, "Pixels of one panel, WxH (default 320x320)");
  cmd->add_option("--every", options->every, "Animation: every K-th frame (default 1)")->check(CLI::Range(1, 100000));
  cmd->callback([&run, options, yaw, pitch] {
    const bool png = ends_with(options->output, ".png"), gif = ends_with(options->output, ".gif");
    if (!png && !gif) throw CLI::ValidationError("--output", "must end in .png or .gif: " + options->output);
    int w = 0, h = 0;
    if (!parse_size_flag(options->size, w, h)) throw CLI::ValidationError("--size", "expected WxH, e.g. 320x240");
    if (w < 32 || h < 48 || w > 4096 || h > 4096)
      throw CLI::ValidationError("--size", "each side must be 32..4096 pixels (height at least 48)");
    const bool custom = yaw->count() > 0 || pitch->count() > 0;
    run = [options, png, w, h, custom] {
      preview::RenderOptions render;
      render.angles = custom ? preview::ViewAngles{options->yaw, options->pitch}
                             : preview::view_angles(*preview::parse_view(options->view));
      render.panel_width = w;
      render.panel_height = h;
      render.poses = options->poses;
      render.every = options->every;
      if (!outputs_writable({options->output}, options->inputs)) return static_cast<int>(kExitOutputError);
      std::vector<preview::Clip> clips;
      if (int code = load_clips(options->inputs, clips); code != kExitOk) return code;
      if (!ok_or_report(preview::check_picture_size(clips, render, !png, options->output))) return static_cast<int>(kExitUsage);
      const Status written = png ? preview::write_contact_sheet(options->output, clips, render)
                                 : preview::write_animation(options->output, clips, render);
      if (!ok_or_report(written)) return static_cast<int>(kExitOutputError);
      std::printf("wrote %s\n", options->output.c_str());
      return static_cast<int>(kExitOk);
    };
  });
}

}  // namespace bvhtok::cli
