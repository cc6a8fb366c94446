// `bvhtok video IN.bvh [IN2.bvh ...] [--audio SPEECH.wav] -o OUT.mp4|DIR/%05d.png`: the clips played by the shaded
// mannequin, side by side, with the speech (video/video_render.hpp).
#include <cstdio>
#include <iostream>
#include <memory>

#include "bvhtok/video/video_render.hpp"
#include "clip_inputs.hpp"
#include "commands.hpp"
#include "progress.hpp"
#include "transcript_flags.hpp"

namespace bvhtok::cli {

namespace {

struct VideoFlags {
  std::vector<std::string> inputs;
  std::string output, audio, target, transcript, size = "1280x720", camera = "front", mode = "full";
  int fps = 30;
  double yaw = 0, pitch = 0, distance = 1;
  bool yaw_given = false, pitch_given = false;
  TranscriptFlags transcript_flags;
};

CameraView camera_view(const std::string& name) {
  if (name == "side") return CameraView::Side;
  if (name == "three-quarter") return CameraView::ThreeQuarter;
  if (name == "upper") return CameraView::Upper;
  return CameraView::Front;
}

bool is_mp4(const std::string& path) {
  return path.size() > 4 && (path.compare(path.size() - 4, 4, ".mp4") == 0 || path.compare(path.size() - 4, 4, ".MP4") == 0);
}

int run_video(const VideoFlags& flags) {
  if (!is_mp4(flags.output) && !is_frame_pattern(flags.output)) {
    std::cerr << flags.output << ": error: video writes an MP4 (OUT.mp4) or numbered PNG frames (DIR/%05d.png)\n";
    return kExitUsage;
  }
  if (is_frame_pattern(flags.output) && !ok_or_report(check_frame_pattern(flags.output))) return kExitUsage;
  std::vector<std::string> inputs = flags.inputs;
  if (!flags.audio.empty()) inputs.push_back(flags.audio);
  if (!flags.target.empty()) inputs.push_back(flags.target);
  if (!flags.transcript.empty()) inputs.push_back(flags.transcript);
  std::string probe = flags.output;  // for frames, the first frame's name (the pattern is checked: one %d)
  if (is_frame_pattern(flags.output)) {
    char first[4096];
    std::snprintf(first, sizeof first, flags.output.c_str(), 0);
    probe = first;
  }
  if (!outputs_writable({probe}, inputs)) return kExitOutputError;
  VideoOptions options;
  if (!parse_size_flag(flags.size, options.width, options.height) || options.width % 2 || options.height % 2 || options.width < 16 ||
      options.height < 16 || options.width > 8192 || options.height > 8192) {
    std::cerr << "error: --size: expected even WxH from 16x16 to 8192x8192, e.g. 1280x720, not '" << flags.size << "'\n";
    return kExitUsage;
  }
  options.fps = flags.fps;
  options.view = camera_view(flags.camera);
  if (flags.yaw_given) options.yaw_degrees = flags.yaw;
  if (flags.pitch_given) options.pitch_degrees = flags.pitch;
  options.distance_scale = flags.distance;
  options.hold_lower_body = flags.mode == "upper";
  std::vector<LabelledClip> read;
  if (int code = read_labelled_clips(flags.inputs, flags.target, read); code != kExitOk) return code;
  std::vector<VideoClip> clips;
  for (LabelledClip& c : read) clips.push_back(VideoClip{std::move(c.label), std::move(c.clip)});
  if (int code = read_speech(flags.audio, options.audio); code != kExitOk) return code;
  if (int code = read_words(flags.transcript, flags.transcript_flags, options.transcript); code != kExitOk) return code;
  std::unique_ptr<ProgressLine> line;
  VideoReport report;
  Expected<VideoReport> written = write_video(flags.output, clips, options, [&](int, int total) {
    if (!line) line = std::make_unique<ProgressLine>("video", total, "frames");
    line->step();
  });
  if (line) line->finish();
  if (!value_or_report(std::move(written), report)) return kExitOutputError;
  for (const std::string& note : report.notes) std::fprintf(stderr, "note: %s\n", note.c_str());
  std::printf("%s: %d frames (%.3f s at %d fps), %dx%d, %zu clip(s)%s; rendered by %s\n", flags.output.c_str(), report.frames,
              report.seconds, options.fps, options.width, options.height, clips.size(), options.audio ? " with the speech" : "",
              report.renderer.c_str());
  return kExitOk;
}

}  // namespace

void add_video_command(CLI::App& app, Runner& run) {
  auto flags = std::make_shared<VideoFlags>();
  CLI::App* cmd = app.add_subcommand("video", "Render clips as an MP4 of a shaded mannequin with the speech (no Blender).");
  cmd->footer(
      "Each clip is played by a mannequin built from its own skeleton (any skeleton: GENEA/TWH, Trinity, CMU, BEAT),\n"
      "side by side, labelled, under one camera framed so every body stays in view for the whole clip. The motion is\n"
      "resampled by time to --fps. With --audio the speech is the MP4's AAC track; the video lasts as long as the\n"
      "longest clip or the audio: a shorter clip holds its last pose, shorter audio is padded with silence (noted).\n"
      "H.264 (yuv420p) + AAC in MP4: plays in browsers, QuickTime, VLC. Drawn with offscreen OpenGL (EGL on Mesa;\n"
      "the software renderer llvmpipe without a GPU). -o DIR/%05d.png writes the frames as PNG instead.\n"
      "Specified in data-spec/video.md.\n\n"
      "Examples:\n"
      "  bvhtok video generated.bvh --audio speech.wav --transcript speech.tsv -o generated.mp4\n"
      "  bvhtok video original.bvh generated.bvh --audio speech.wav -o compare.mp4 --camera upper --mode upper\n"
      "  bvhtok video take.bvh -o frames/%05d.png --size 640x360 --fps 10\n"
      "  bvhtok video generated.bvh --audio speech.wav --target my_avatar.glb -o on_my_avatar.mp4");
  cmd->add_option("inputs", flags->inputs, "The clips (BVH), shown left to right")->required()->check(kInputFile);
  cmd->add_option("-o,--output", flags->output, "OUT.mp4, or DIR/%05d.png for numbered PNG frames")->required();
  cmd->add_option("--audio", flags->audio, "The speech (WAV or any format libsndfile reads; mixed to mono)")->check(kInputFile);
  cmd->add_option("--target", flags->target,
                  "Retarget every clip onto this character first (BVH, glTF, FBX or Collada, as bvhtok retarget --to; "
                  "joints matched by name): the mannequin is then the character's skeleton")
      ->check(kInputFile);
  cmd->add_option("--transcript", flags->transcript,
                  "The words (GENEA TSV, speech-to-text JSON or Praat TextGrid), shown as captions while spoken")
      ->check(kInputFile);
  add_transcript_flags(*cmd, flags->transcript_flags);
  cmd->add_option("--fps", flags->fps, "Video frames per second (default 30)")->check(CLI::Range(1, 240));
  cmd->add_option("--size", flags->size, "Width x height in pixels, both even, 16 to 8192 (default 1280x720)");
  cmd->add_option("--camera", flags->camera, "front (default), side, three-quarter, or upper (front, knees up)")
      ->check(CLI::IsMember({"front", "side", "three-quarter", "upper"}));
  cmd->add_option("--yaw", flags->yaw, "Camera yaw in degrees (0: from the front, +Z; 90: from +X), over the --camera's")
      ->check(CLI::Range(-360.0, 360.0))
      ->each([flags](const std::string&) { flags->yaw_given = true; });
  cmd->add_option("--pitch", flags->pitch, "Camera pitch in degrees above the horizontal, over the --camera's")
      ->check(CLI::Range(-89.0, 89.0))
      ->each([flags](const std::string&) { flags->pitch_given = true; });
  cmd->add_option("--distance", flags->distance, "Camera distance as a multiple of the automatic framing's (default 1)")
      ->check(CLI::Range(0.2, 20.0));
  cmd->add_option("--mode", flags->mode, "full (default), or upper: hips and legs held at the first frame, as GENEA's upper-body videos")
      ->check(CLI::IsMember({"full", "upper"}));
  cmd->callback([&run, flags] { run = [flags] { return run_video(*flags); }; });
}

}  // namespace bvhtok::cli
