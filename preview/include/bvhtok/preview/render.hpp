// Stick figures of BVH clips: one pose as bones (anti-aliased 2.5-px lines) and joints (dots),
// left side blue, right side red, centre dark grey, over a ground grid at the clip's lowest point
// and above a label "frame F  T.TT s". Contact sheets (N poses of each clip, one PNG) and
// animations (every K-th frame, one GIF) of one clip or of several side by side, all with one
// camera and one scale. See data-spec/render.md.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "bvhtok/preview/camera.hpp"
#include "bvhtok/preview/image.hpp"
#include "bvhtok/skeleton/body_side.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok::preview {

/// Which side of the body a joint is on, from its name (skeleton/body_side.hpp).
using Side = BodySide;

/// The side a joint name names: skeleton/body_side.hpp's body_side_of_name (`_l_`/`_r_`, `Left`/`Right`,
/// `left`/`right`, prefix `l_`/`r_`, suffix `_L`/`_R`).
Side side_of_name(std::string_view name);

/// The colours of the drawings.
struct Colours {
  Rgb background{250, 250, 248};
  Rgb grid{205, 208, 212};
  Rgb left{40, 100, 220};    ///< bones and joints on the left side
  Rgb right{215, 45, 40};    ///< bones and joints on the right side
  Rgb centre{55, 55, 60};    ///< spine, head, root
  Rgb text{20, 20, 20};
};

/// The default colours (also the first entries of the GIF palette).
const Colours& default_colours();

/// A clip ready to draw: its skeleton, world positions of every node in every frame, and a name.
struct Clip {
  std::string name;         ///< the caption (e.g. the file name); empty for none
  Skeleton skeleton;
  WorldPoses world;         ///< forward kinematics of every frame (file units)
  double frame_time = 0;    ///< seconds per frame
  double nominal_fps = 0;   ///< frames per second as labelled (Bvh::nominal_fps)
  std::vector<Side> sides;  ///< per node; End Sites take their parent's side
};

/// A Clip of `bvh` (runs forward kinematics over every frame), captioned `name`.
Clip make_clip(const Bvh& bvh, std::string name);

/// What to draw and how large.
struct RenderOptions {
  ViewAngles angles;           ///< camera direction, degrees
  int panel_width = 320;       ///< pixels of one pose panel
  int panel_height = 320;      ///< pixels of one pose panel (label and caption bands included)
  int poses = 8;               ///< contact sheet: poses per clip, evenly spaced over the clip
  int every = 1;               ///< animation: draw every K-th frame
  Colours colours = default_colours();
};

/// The camera and ground shared by every panel of a rendering of `clips`.
struct Scene {
  Camera camera;               ///< framing every joint of every clip over every frame
  double ground_y = 0;         ///< the lowest joint height over all frames (file units)
  int caption_height = 0;      ///< pixels above the drawing area for the clip's name (0: no names)
  int label_height = 0;        ///< pixels below the drawing area for the frame label
  Image background;            ///< one empty panel: background and ground grid
};

/// The shared scene of `clips` for panels of `options`' size (a caption band when there are several clips).
Scene make_scene(const std::vector<Clip>& clips, const RenderOptions& options);

/// Draws frame `frame` of `clip` into a panel of `scene` with its top-left corner at (x, y) in
/// `image`: background, grid, bones, joints, caption and label.
void draw_panel(Image& image, int x, int y, const Scene& scene, const Clip& clip, int frame,
                const RenderOptions& options);

/// The frames a contact sheet shows: `count` frames evenly spaced from the first to the last
/// (fewer when the clip is shorter).
std::vector<int> contact_frames(int frames, int count);

/// A contact sheet: for one clip, its poses in a grid of ceil(sqrt(N)) columns; for several
/// clips, one column per clip (each captioned with its name) and one row per pose.
Image render_contact_sheet(const std::vector<Clip>& clips, const RenderOptions& options);

/// An animation's plan: one output frame for every `options.every`-th frame of the first clip's
/// timeline, as long as the longest clip; each clip shows its frame nearest in time (a shorter clip
/// holds its last frame). Frames are one panel per clip side by side (width = clips x panel width).
struct Animation {
  int width = 0;                             ///< pixels: clips x panel width
  int height = 0;                            ///< pixels: panel height
  std::vector<std::vector<int>> frames;      ///< [output frame][clip]: the clip frame shown
  std::vector<int> delays_cs;                ///< display time of each output frame, 1/100 s (every x
                                             ///< frame_time, the rounding carried over so the total is exact)
};

/// The plan of the animation of `clips`.
Animation plan_animation(const std::vector<Clip>& clips, const RenderOptions& options);

/// Draws output frame `index` of `plan` into `image` (resized to plan.width x plan.height).
void draw_animation_frame(Image& image, const Scene& scene, const std::vector<Clip>& clips, const Animation& plan,
                          int index, const RenderOptions& options);

/// Renders and writes the animation of `clips` as a looping GIF at `path` (atomically), frame by frame.
Status write_animation(const std::string& path, const std::vector<Clip>& clips, const RenderOptions& options);

/// Renders and writes the contact sheet of `clips` as a PNG at `path` (atomically).
/// Refuses a contact sheet (or, with `animation`, a GIF frame) of `clips` larger than the picture
/// limits (check_image_size); write_contact_sheet and write_animation check it too.
Status check_picture_size(const std::vector<Clip>& clips, const RenderOptions& options, bool animation, const std::string& path);

Status write_contact_sheet(const std::string& path, const std::vector<Clip>& clips, const RenderOptions& options);

}  // namespace bvhtok::preview
