#include "bvhtok/preview/render.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "bvhtok/preview/text.hpp"

namespace bvhtok::preview {

namespace {

// ---------------------------------------------------------------------------------------------
// Anti-aliased capsules (a segment of `radius` pixels; a dot when a == b), clipped to a rectangle.

struct Rect {
  int x0, y0, x1, y1;  // [x0, x1) x [y0, y1)
};

void draw_capsule(Image& image, const Rect& clip, Eigen::Vector2d a, Eigen::Vector2d b, double radius, Rgb colour) {
  const double reach = radius + 1.0;
  const int x0 = std::max(clip.x0, static_cast<int>(std::floor(std::min(a.x(), b.x()) - reach)));
  const int x1 = std::min(clip.x1, static_cast<int>(std::ceil(std::max(a.x(), b.x()) + reach)));
  const int y0 = std::max(clip.y0, static_cast<int>(std::floor(std::min(a.y(), b.y()) - reach)));
  const int y1 = std::min(clip.y1, static_cast<int>(std::ceil(std::max(a.y(), b.y()) + reach)));
  if (x0 >= x1 || y0 >= y1) return;
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const Eigen::Vector2d p(x + 0.5, y + 0.5);
      const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
      const double d = (p - (a + t * ab)).norm();
      const double coverage = radius + 0.5 - d;
      if (coverage > 0) image.blend(x, y, colour, std::min(coverage, 1.0));
    }
  }
}

Rgb side_colour(const Colours& c, Side side) { return side == Side::Left ? c.left : side == Side::Right ? c.right : c.centre; }

// A "nice" grid step (1, 2 or 5 x 10^k) for about `cells` cells over `extent`.
double grid_step(double extent, int cells) {
  const double raw = std::max(extent, 1e-6) / cells;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * decade >= raw) return m * decade;
  return 10 * decade;
}

int text_scale(const RenderOptions& options) { return std::min(options.panel_width, options.panel_height) >= 240 ? 2 : 1; }

}  // namespace

Side side_of_name(std::string_view name) { return body_side_of_name(std::string(name)); }

const Colours& default_colours() {
  static const Colours c;
  return c;
}

Clip make_clip(const Bvh& bvh, std::string name) {
  Clip clip;
  clip.name = std::move(name);
  clip.skeleton = bvh.skeleton;
  clip.world = forward_kinematics(bvh);
  clip.frame_time = bvh.frame_time;
  clip.nominal_fps = bvh.frame_time > 0 ? bvh.nominal_fps() : 0;
  const Skeleton& s = clip.skeleton;
  clip.sides.resize(static_cast<std::size_t>(s.size()));
  for (int n = 0; n < s.size(); ++n) {
    const Joint& j = s.node(n);
    clip.sides[static_cast<std::size_t>(n)] =
        j.end_site && j.parent >= 0 ? clip.sides[static_cast<std::size_t>(j.parent)] : side_of_name(j.name);
  }
  return clip;
}

Scene make_scene(const std::vector<Clip>& clips, const RenderOptions& options) {
  Scene scene;
  const int scale = text_scale(options);
  scene.label_height = 7 * scale + 4 * scale;
  scene.caption_height = clips.size() > 1 ? 7 * scale + 4 * scale : 0;
  const int draw_h = std::max(1, options.panel_height - scene.label_height - scene.caption_height);

  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Clip& clip : clips)
    for (std::size_t i = 0; i < clip.world.positions.size(); ++i) {
      lo = lo.cwiseMin(clip.world.positions[i]);
      hi = hi.cwiseMax(clip.world.positions[i]);
    }
  if (!(lo.x() <= hi.x())) lo.setConstant(-1), hi.setConstant(1);
  scene.ground_y = lo.y();
  std::vector<Eigen::Vector3d> corners;
  for (int k = 0; k < 8; ++k)
    corners.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  scene.camera = frame_points(corners, options.angles, options.panel_width, draw_h);

  // The empty panel: background, then the grid on y = ground over the clips' x/z extent (+15 %).
  scene.background = Image(options.panel_width, options.panel_height, options.colours.background);
  const Rect area{0, scene.caption_height, options.panel_width, scene.caption_height + draw_h};
  const double extent = std::max(hi.x() - lo.x(), hi.z() - lo.z());
  const double step = grid_step(extent * 1.3, 8);
  const double gx0 = std::floor((lo.x() - 0.15 * extent) / step) * step, gx1 = std::ceil((hi.x() + 0.15 * extent) / step) * step;
  const double gz0 = std::floor((lo.z() - 0.15 * extent) / step) * step, gz1 = std::ceil((hi.z() + 0.15 * extent) / step) * step;
  const Eigen::Vector2d shift(0, scene.caption_height);
  const auto line = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    draw_capsule(scene.background, area, scene.camera.project(a) + shift, scene.camera.project(b) + shift, 0.5,
                 options.colours.grid);
  };
  for (double x = gx0; x <= gx1 + 1e-9 * step; x += step) line({x, scene.ground_y, gz0}, {x, scene.ground_y, gz1});
  for (double z = gz0; z <= gz1 + 1e-9 * step; z += step) line({gx0, scene.ground_y, z}, {gx1, scene.ground_y, z});
  return scene;
}

void draw_panel(Image& image, int x, int y, const Scene& scene, const Clip& clip, int frame,
                const RenderOptions& options) {
  image.paste(scene.background, x, y);
  const int scale = text_scale(options);
  const int draw_h = scene.camera.height;
  const Rect area{std::max(0, x), std::max(0, y + scene.caption_height), std::min(image.width, x + options.panel_width),
                  std::min(image.height, y + scene.caption_height + draw_h)};
  const Eigen::Vector2d shift(x, y + scene.caption_height);
  const Skeleton& s = clip.skeleton;
  const double bone_radius = std::max(1.25, options.panel_width / 256.0);
  const double dot_radius = bone_radius + 1.5;
  if (frame >= 0 && frame < clip.world.frames) {
    std::vector<Eigen::Vector2d> pixels(static_cast<std::size_t>(s.size()));
    for (int n = 0; n < s.size(); ++n)
      pixels[static_cast<std::size_t>(n)] = scene.camera.project(clip.world.positions[clip.world.at(frame, n)]) + shift;
    // Centre bones first, so that limbs crossing the body stay visible.
    for (int pass = 0; pass < 2; ++pass)
      for (int n = 0; n < s.size(); ++n) {
        const int p = s.node(n).parent;
        const Side side = clip.sides[static_cast<std::size_t>(n)];
        if (p < 0 || (pass == 0) != (side == Side::Centre)) continue;
        draw_capsule(image, area, pixels[static_cast<std::size_t>(p)], pixels[static_cast<std::size_t>(n)], bone_radius,
                     side_colour(options.colours, side));
      }
    for (int n = 0; n < s.size(); ++n) {
      if (s.node(n).end_site) continue;
      const Eigen::Vector2d& q = pixels[static_cast<std::size_t>(n)];
      draw_capsule(image, area, q, q, dot_radius, side_colour(options.colours, clip.sides[static_cast<std::size_t>(n)]));
    }
  }
  if (scene.caption_height > 0) {
    std::string caption = clip.name;  // in capitals: the font's only lower-case letter is the label's 's'
    for (char& ch : caption)
      if (ch >= 'a' && ch <= 'z') ch = static_cast<char>(ch - 'a' + 'A');
    draw_text_centred(image, x, options.panel_width, y + 2 * scale, caption, scale, options.colours.text);
  }
  char label[64];
  std::snprintf(label, sizeof label, "frame %d  %.2f s", frame, frame * clip.frame_time);
  draw_text_centred(image, x, options.panel_width, y + scene.caption_height + draw_h + 2 * scale, label, scale,
                    options.colours.text);
}

std::vector<int> contact_frames(int frames, int count) {
  std::vector<int> out;
  const int n = std::min(frames, count);
  if (n <= 0) return out;
  if (n == 1) return {0};
  for (int i = 0; i < n; ++i)
    out.push_back(static_cast<int>(std::lround(static_cast<double>(i) * (frames - 1) / (n - 1))));
  return out;
}

namespace {
// Which frames each panel of a contact sheet shows: one clip fills a near-square grid, several clips
// one column each.
struct SheetLayout {
  int columns = 0, rows = 0;
  std::vector<std::vector<int>> frames;  // per clip
};

SheetLayout sheet_layout(const std::vector<Clip>& clips, const RenderOptions& options) {
  SheetLayout layout;
  for (const Clip& clip : clips) layout.frames.push_back(contact_frames(clip.world.frames, options.poses));
  if (clips.size() == 1) {
    const int n = std::max<int>(1, static_cast<int>(layout.frames[0].size()));
    layout.columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
    layout.rows = (n + layout.columns - 1) / layout.columns;
    return layout;
  }
  layout.columns = static_cast<int>(clips.size());
  layout.rows = 1;
  for (const std::vector<int>& f : layout.frames) layout.rows = std::max(layout.rows, static_cast<int>(f.size()));
  return layout;
}
}  // namespace

Image render_contact_sheet(const std::vector<Clip>& clips, const RenderOptions& options) {
  if (clips.empty()) return {};
  const Scene scene = make_scene(clips, options);
  const int pw = options.panel_width, ph = options.panel_height;
  const SheetLayout layout = sheet_layout(clips, options);
  Image sheet(layout.columns * pw, layout.rows * ph, options.colours.background);
  if (clips.size() == 1) {
    const std::vector<int>& frames = layout.frames[0];
    for (std::size_t i = 0; i < frames.size(); ++i)
      draw_panel(sheet, static_cast<int>(i) % layout.columns * pw, static_cast<int>(i) / layout.columns * ph, scene,
                 clips[0], frames[i], options);
    return sheet;
  }
  for (std::size_t c = 0; c < clips.size(); ++c)
    for (std::size_t r = 0; r < layout.frames[c].size(); ++r)
      draw_panel(sheet, static_cast<int>(c) * pw, static_cast<int>(r) * ph, scene, clips[c], layout.frames[c][r], options);
  return sheet;
}

Animation plan_animation(const std::vector<Clip>& clips, const RenderOptions& options) {
  Animation plan;
  if (clips.empty()) return plan;
  plan.width = static_cast<int>(clips.size()) * options.panel_width;
  plan.height = options.panel_height;
  const int every = std::max(1, options.every);
  const double dt = clips[0].frame_time > 0 ? clips[0].frame_time : 0.05;
  double duration = 0;
  for (const Clip& clip : clips) duration = std::max(duration, std::max(0, clip.world.frames - 1) * clip.frame_time);
  const long count = std::max(1L, static_cast<long>(std::floor(duration / (every * dt) + 1e-6)) + 1);
  for (long k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) * every * dt;
    std::vector<int> row;
    for (const Clip& clip : clips) {
      const long f = clip.frame_time > 0 ? std::lround(t / clip.frame_time) : 0;
      row.push_back(static_cast<int>(std::clamp<long>(f, 0, std::max(0, clip.world.frames - 1))));
    }
    plan.frames.push_back(std::move(row));
    const long shown = std::lround(static_cast<double>(k) * every * dt * 100.0);
    const long next = std::lround(static_cast<double>(k + 1) * every * dt * 100.0);
    plan.delays_cs.push_back(static_cast<int>(std::max(1L, next - shown)));
  }
  return plan;
}

void draw_animation_frame(Image& image, const Scene& scene, const std::vector<Clip>& clips, const Animation& plan,
                          int index, const RenderOptions& options) {
  if (image.width != plan.width || image.height != plan.height)
    image = Image(plan.width, plan.height, options.colours.background);
  for (std::size_t c = 0; c < clips.size(); ++c)
    draw_panel(image, static_cast<int>(c) * options.panel_width, 0, scene, clips[c],
               plan.frames[static_cast<std::size_t>(index)][c], options);
}

Status write_animation(const std::string& path, const std::vector<Clip>& clips, const RenderOptions& options) {
  if (clips.empty()) return file_error(path, "nothing to render");
  const Scene scene = make_scene(clips, options);
  if (Status s = check_picture_size(clips, options, true, path); !s) return s;
  const Animation plan = plan_animation(clips, options);
  return write_gif(
      path, plan.width, plan.height, static_cast<int>(plan.frames.size()),
      [&](int i, Image& frame) { draw_animation_frame(frame, scene, clips, plan, i, options); }, plan.delays_cs);
}

Status check_picture_size(const std::vector<Clip>& clips, const RenderOptions& options, bool animation, const std::string& path) {
  const double width = options.panel_width, height = options.panel_height;
  if (animation) return check_image_size(static_cast<double>(clips.size()) * width, height, path);
  const SheetLayout layout = sheet_layout(clips, options);
  return check_image_size(layout.columns * width, layout.rows * height, path);
}

Status write_contact_sheet(const std::string& path, const std::vector<Clip>& clips, const RenderOptions& options) {
  if (clips.empty()) return file_error(path, "nothing to render");
  if (Status s = check_picture_size(clips, options, false, path); !s) return s;
  return write_png(path, render_contact_sheet(clips, options));
}

}  // namespace bvhtok::preview
