// `bvhtok view IN.bvh [IN2.bvh ...] [--audio SPEECH.wav] [--transcript T] -o OUT.html`: a three.js player of the
// clips, with the speech, in one self-contained HTML file (webplayer/web_player.hpp).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "bvhtok/webplayer/web_player.hpp"
#include "clip_inputs.hpp"
#include "commands.hpp"
#include "transcript_flags.hpp"

namespace bvhtok::cli {

namespace {

struct ViewFlags {
  std::vector<std::string> inputs;
  std::string output, audio, target, transcript, title;
  double yaw = 0, pitch = 8;
  TranscriptFlags transcript_flags;
};

bool is_html(const std::string& path) {
  for (const char* suffix : {".html", ".htm", ".HTML", ".HTM"}) {
    const std::string s = suffix;
    if (path.size() > s.size() && path.compare(path.size() - s.size(), s.size(), s) == 0) return true;
  }
  return false;
}

// A device or a FIFO (/dev/stdout, a pipe to a server) takes the page whatever its name.
bool is_stream(const std::string& path) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  return !ec && (status.type() == std::filesystem::file_type::character || status.type() == std::filesystem::file_type::fifo);
}

int run_view(const ViewFlags& flags) {
  std::vector<std::string> inputs = flags.inputs;
  for (const std::string* extra : {&flags.audio, &flags.target, &flags.transcript})
    if (!extra->empty()) inputs.push_back(*extra);
  if (!outputs_writable({flags.output}, inputs)) return kExitOutputError;
  if (!is_html(flags.output) && !is_stream(flags.output)) {
    std::cerr << flags.output << ": error: view writes an HTML page: name it OUT.html\n";
    return kExitUsage;
  }
  std::vector<LabelledClip> read;
  if (int code = read_labelled_clips(flags.inputs, flags.target, read); code != kExitOk) return code;
  std::vector<WebPlayerClip> clips;
  for (LabelledClip& c : read) clips.push_back(WebPlayerClip{std::move(c.label), std::move(c.clip)});
  WebPlayerOptions options;
  options.title = flags.title;
  options.yaw_degrees = flags.yaw;
  options.pitch_degrees = flags.pitch;
  if (int code = read_speech(flags.audio, options.audio); code != kExitOk) return code;
  if (int code = read_words(flags.transcript, flags.transcript_flags, options.transcript); code != kExitOk) return code;
  WebPlayerReport report;
  if (!value_or_report(write_web_player(flags.output, clips, options), report)) return kExitOutputError;
  for (const std::string& note : report.notes) std::fprintf(stderr, "note: %s\n", note.c_str());
  std::printf("%s: %zu clip(s), %.3f s%s%s; %.1f MB (motion %.1f MB, speech %.1f MB)\n", flags.output.c_str(), clips.size(),
              report.seconds, options.audio ? " with the speech" : "", options.transcript ? " and captions" : "",
              static_cast<double>(report.bytes) / 1e6, static_cast<double>(report.motion_bytes) / 1e6,
              static_cast<double>(report.audio_bytes) / 1e6);
  return kExitOk;
}

}  // namespace

void add_view_command(CLI::App& app, Runner& run) {
  auto flags = std::make_shared<ViewFlags>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Write a 3D player of clips, with their speech, as one self-contained HTML page (opens offline in any browser).");
  cmd->footer(
      "Each clip is played by a shaded mannequin built from its own skeleton (as bvhtok video draws it), side by side,\n"
      "labelled, in three.js (built into the page: no network, nothing to install). The camera starts framed on every\n"
      "body over the whole clip; drag to orbit, right-drag to pan, wheel to zoom. Play/pause (space), the scrubber,\n"
      "arrow keys (one frame) and the speed menu move the speech too: while it plays, the speech is the clock. With\n"
      "--transcript the words show as captions while spoken. A shorter clip holds its last pose. The page's address\n"
      "can start it somewhere: page.html#frame=120, #t=4.5, #speed=0.5, #play. Specified in data-spec/web-player.md.\n\n"
      "Examples:\n"
      "  bvhtok view take.bvh -o take.html\n"
      "  bvhtok view generated.bvh --audio speech.wav --transcript speech.tsv -o generated.html\n"
      "  bvhtok view original.bvh generated.bvh --audio speech.wav -o compare.html\n"
      "  bvhtok view generated.bvh --audio speech.wav --target my_avatar.glb -o on_my_avatar.html");
  cmd->add_option("inputs", flags->inputs, "The clips (BVH), shown left to right")->required()->check(kInputFile);
  cmd->add_option("-o,--output", flags->output, "The page to write: OUT.html")->required();
  cmd->add_option("--audio", flags->audio, "The speech (WAV or any format libsndfile reads; mixed to mono, embedded as WAV)")
      ->check(kInputFile);
  cmd->add_option("--transcript", flags->transcript,
                  "The words (GENEA TSV, speech-to-text JSON or Praat TextGrid), shown as captions while spoken")
      ->check(kInputFile);
  add_transcript_flags(*cmd, flags->transcript_flags);
  cmd->add_option("--target", flags->target,
                  "Retarget every clip onto this character first (BVH, glTF, FBX or Collada, as bvhtok retarget --to)")
      ->check(kInputFile);
  cmd->add_option("--title", flags->title, "The page's title (default: the clips' names)");
  cmd->add_option("--yaw", flags->yaw, "Starting camera yaw in degrees (0: from the front, +Z; 90: from +X)")->check(CLI::Range(-360.0, 360.0));
  cmd->add_option("--pitch", flags->pitch, "Starting camera pitch in degrees above the horizontal (default 8)")->check(CLI::Range(-89.0, 89.0));
  cmd->callback([&run, flags] { run = [flags] { return run_view(*flags); }; });
}

}  // namespace bvhtok::cli
