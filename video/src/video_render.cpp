#include "bvhtok/video/video_render.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <future>

#include "bvhtok/motion/resample.hpp"
#include "bvhtok/preview/image.hpp"
#include "bvhtok/preview/text.hpp"
#include "bvhtok/video/mp4_writer.hpp"
#include "bvhtok/video/scene_renderer.hpp"
#include "figure.hpp"
#include "framing.hpp"

namespace bvhtok {
inline namespace video {

namespace {

using video_internal::Figure;

struct ViewAngles {
  double yaw, pitch;
};

ViewAngles view_angles(const VideoOptions& options) {
  ViewAngles a{0, 8};
  if (options.view == CameraView::Side) a = {90, 8};
  if (options.view == CameraView::ThreeQuarter) a = {35, 12};
  if (options.view == CameraView::Upper) a = {0, 5};
  if (options.yaw_degrees) a.yaw = *options.yaw_degrees;
  if (options.pitch_degrees) a.pitch = *options.pitch_degrees;
  return a;
}

// The figures side by side along x, each clip's start at its slot; one slot is the widest clip plus 0.5 m.
Expected<std::vector<Figure>> lay_out(const std::vector<VideoClip>& clips, const VideoOptions& options) {
  std::vector<Bvh> resampled;
  for (const VideoClip& c : clips) {
    if (c.clip.frames < 1) return general_error(c.label + ": the clip has no frames");
    Expected<Bvh> at_rate = resample_to_fps(c.clip, options.fps);
    if (!at_rate) return Error{c.label, 0, 0, at_rate.error().message};
    resampled.push_back(std::move(at_rate).value());
  }
  double widest = 0;
  for (const Bvh& clip : resampled) {
    const Figure f = video_internal::make_figure(clip, 0, options.hold_lower_body);
    double low = 0, high = 0;
    for (const Eigen::Vector3d& p : video_internal::all_positions(f)) {
      low = std::min(low, p.x());
      high = std::max(high, p.x());
    }
    widest = std::max(widest, high - low);
  }
  const double slot = widest + 0.5;
  std::vector<Figure> figures;
  for (std::size_t i = 0; i < resampled.size(); ++i) {
    const double x = (static_cast<double>(i) - (static_cast<double>(resampled.size()) - 1) / 2) * slot;
    figures.push_back(video_internal::make_figure(resampled[i], x, options.hold_lower_body));
  }
  return figures;
}

// What the camera frames: every node of every frame; for the upper view only those above the lowest 30 %.
std::vector<Eigen::Vector3d> framed_points(const std::vector<Figure>& figures, const VideoOptions& options) {
  std::vector<Eigen::Vector3d> points;
  for (const Figure& f : figures) {
    const std::vector<Eigen::Vector3d> p = video_internal::all_positions(f);
    points.insert(points.end(), p.begin(), p.end());
  }
  if (options.view != CameraView::Upper || points.empty()) return points;
  double low = points[0].y(), high = points[0].y();
  for (const Eigen::Vector3d& p : points) {
    low = std::min(low, p.y());
    high = std::max(high, p.y());
  }
  std::vector<Eigen::Vector3d> upper;
  for (const Eigen::Vector3d& p : points)
    if (p.y() >= low + 0.3 * (high - low)) upper.push_back(p);
  return upper;
}

Floor floor_under(const std::vector<Figure>& figures) {
  Floor floor;
  double low = 0;
  bool first = true;
  Eigen::Vector2d centre(0, 0);
  for (const Figure& f : figures)
    for (const Eigen::Vector3d& p : video_internal::all_positions(f)) {
      low = first ? p.y() : std::min(low, p.y());
      first = false;
    }
  for (const Figure& f : figures) centre += Eigen::Vector2d(f.world.positions[0].x(), f.world.positions[0].z());
  floor.y = static_cast<float>(std::min(low, 0.0));
  floor.centre = (centre / static_cast<double>(std::max<std::size_t>(1, figures.size()))).cast<float>();
  floor.half_extent = static_cast<float>(2.5 + 1.0 * static_cast<double>(figures.size()));
  return floor;
}

void draw_caption(preview::Image& image, const std::string& caption) {
  if (caption.empty()) return;
  const int scale = std::max(1, image.height / 240);
  preview::draw_text_centred(image, 0, image.width, image.height - 7 * scale - 10 * scale, caption, scale, preview::Rgb{30, 30, 36});
}

void draw_labels(preview::Image& image, const std::vector<VideoClip>& clips) {
  const int scale = std::max(1, image.height / 360);
  const int slot = image.width / static_cast<int>(clips.size());
  for (std::size_t i = 0; i < clips.size(); ++i)
    preview::draw_text_centred(image, static_cast<int>(i) * slot, slot, 8 * scale, clips[i].label, scale, preview::Rgb{40, 40, 48});
}

// The speech padded with silence to `seconds` when shorter; AAC takes the common rates only, others go to 48 kHz.
std::vector<float> audio_for_video(const Audio& audio, double seconds, int& rate, std::vector<std::string>& notes) {
  static const int kAacRates[] = {8000, 11025, 12000, 16000, 22050, 24000, 32000, 44100, 48000, 64000, 88200, 96000};
  rate = audio.sample_rate;
  std::vector<float> samples = audio.samples;
  if (std::find(std::begin(kAacRates), std::end(kAacRates), rate) == std::end(kAacRates)) {
    samples = resample_audio(samples, rate, 48000);
    rate = 48000;
  }
  const std::size_t wanted = static_cast<std::size_t>(std::llround(seconds * rate));
  if (samples.size() < wanted) {
    char note[160];
    std::snprintf(note, sizeof note, "the audio (%.3f s) is padded with silence to the motion's %.3f s", audio.duration(), seconds);
    notes.push_back(note);
    samples.resize(wanted, 0.0f);
  }
  return samples;
}

}  // namespace

bool is_frame_pattern(const std::string& output) { return output.find('%') != std::string::npos; }

Status check_frame_pattern(const std::string& pattern) {
  int conversions = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < pattern.size() && j - i <= 3 && std::isdigit(static_cast<unsigned char>(pattern[j]))) ++j;
    if (j >= pattern.size() || pattern[j] != 'd' || ++conversions > 1)
      return file_error(pattern, "a frame pattern holds exactly one %d, with at most two digits of width (frames/%05d.png)");
    i = j;
  }
  if (conversions != 1) return file_error(pattern, "a frame pattern holds exactly one %d (frames/%05d.png)");
  if (pattern.size() < 4 || pattern.compare(pattern.size() - 4, 4, ".png") != 0)
    return file_error(pattern, "a frame pattern names PNG files: it ends in .png (frames/%05d.png)");
  return {};
}

Expected<VideoReport> write_video(const std::string& output, const std::vector<VideoClip>& clips, const VideoOptions& options,
                                  const VideoProgress& progress) {
  if (clips.empty()) return general_error("no clip to show");
  if (is_frame_pattern(output))
    if (Status pattern = check_frame_pattern(output); !pattern) return pattern.error();
  Expected<std::vector<Figure>> figures = lay_out(clips, options);
  if (!figures) return figures.error();
  VideoReport report;
  int motion_frames = 0;
  for (const Figure& f : *figures) motion_frames = std::max(motion_frames, f.world.frames);
  const int audio_frames = options.audio ? static_cast<int>(std::ceil(options.audio->duration() * options.fps - 1e-9)) : 0;
  report.frames = std::max(motion_frames, audio_frames);
  report.seconds = static_cast<double>(report.frames) / options.fps;
  for (std::size_t i = 0; i < clips.size(); ++i)
    if ((*figures)[i].world.frames < report.frames)
      report.notes.push_back(clips[i].label + " is shorter than the video: it holds its last pose from " +
                             std::to_string((*figures)[i].world.frames) + " of " + std::to_string(report.frames) + " frames");

  Expected<SceneRenderer> renderer = SceneRenderer::create(options.width, options.height);
  if (!renderer) return renderer.error();
  report.renderer = renderer->renderer_name();
  const ViewAngles angles = view_angles(options);
  const Camera3d camera = video_internal::frame_box(framed_points(*figures, options), angles.yaw, angles.pitch, options.width,
                                                    options.height, options.distance_scale);
  Floor floor = floor_under(*figures);

  std::optional<Mp4Writer> mp4;
  int audio_rate = 0;
  std::vector<float> samples;
  if (!is_frame_pattern(output)) {
    if (options.audio) samples = audio_for_video(*options.audio, report.seconds, audio_rate, report.notes);
    Mp4Settings settings;
    settings.width = options.width;
    settings.height = options.height;
    settings.fps = options.fps;
    settings.audio_rate = audio_rate;
    Expected<Mp4Writer> writer = Mp4Writer::create(settings);
    if (!writer) return Error{output, 0, 0, writer.error().message};
    mp4.emplace(std::move(writer).value());
  }
  // Two stages in step: while frame k is labelled and encoded (or written) on a second thread, frame k + 1 is
  // drawn into the other image.
  preview::Image images[2];
  std::future<Status> finishing;
  const auto finish_frame = [&](int frame, preview::Image& image) -> Status {
    draw_labels(image, clips);
    if (options.transcript) draw_caption(image, caption_at(*options.transcript, static_cast<double>(frame) / options.fps));
    if (mp4) {
      Status added = mp4->add_frame(image.pixels.data());
      return added ? added : Status{Error{output, 0, 0, added.error().message}};
    }
    char name[4096];
    std::snprintf(name, sizeof name, output.c_str(), frame);
    return preview::write_png(name, image);
  };
  const auto wait_for_last = [&](int done) -> Status {
    if (!finishing.valid()) return {};
    Status status = finishing.get();
    if (status && progress) progress(done, report.frames);
    return status;
  };
  std::vector<SkinnedMesh> meshes;
  for (const Figure& f : *figures) meshes.push_back(video_internal::skinned_mesh(f));
  if (Status uploaded = renderer->set_figures(meshes); !uploaded) return uploaded.error();
  std::vector<std::vector<JointTransform>> poses(figures->size());
  for (int frame = 0; frame < report.frames; ++frame) {
    floor.contacts.clear();
    for (std::size_t i = 0; i < figures->size(); ++i) {
      const Figure& f = (*figures)[i];
      video_internal::joint_transforms(f, frame, poses[i]);
      const Eigen::Vector3d& root = f.world.positions[f.world.at(std::min(frame, f.world.frames - 1), 0)];
      floor.contacts.emplace_back(static_cast<float>(root.x()), static_cast<float>(root.z()));
    }
    preview::Image& image = images[frame % 2];
    Status drawn = renderer->render(poses, camera, floor, image);
    if (Status last = wait_for_last(frame); !last) return last.error();
    if (!drawn) return drawn.error();
    finishing = std::async(std::launch::async, finish_frame, frame, std::ref(image));
  }
  if (Status last = wait_for_last(report.frames); !last) return last.error();
  if (mp4) {
    if (Status added = mp4->add_audio(samples); !added) return Error{output, 0, 0, added.error().message};
    if (Status done = mp4->finish(output); !done) return done.error();
  }
  return report;
}

}  // namespace video
}  // namespace bvhtok
