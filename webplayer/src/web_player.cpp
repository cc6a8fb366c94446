#include "bvhtok/webplayer/web_player.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bvhtok/base/base64.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/base/json_text.hpp"
#include "bvhtok/base/utf8.hpp"
#include "bvhtok/interchange/gltf_export.hpp"
#include "bvhtok/interchange/scene_units.hpp"
#include "bvhtok/motion/captions.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "embedded_scripts.hpp"

namespace bvhtok {
inline namespace webplayer {

namespace {

using webplayer_internal::gltf_loader_js;
using webplayer_internal::orbit_controls_js;
using webplayer_internal::player_js;
using webplayer_internal::three_js;

// Where a clip stands in the scene (metres, Y up, as its GLB places it): the offset its GLB gets, and the box
// around its body over every frame once offset: the box of its nodes grown by the mannequin's flesh (capsules
// up to 6 % of the figure's height thick, the head 12 % above the head joint, the feet 4 % below).
struct Placement {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d low = Eigen::Vector3d::Zero(), high = Eigen::Vector3d::Zero();
};

// The clip's FK in scene metres (the GLB's units: guess_scene_units, Y up).
WorldPoses scene_poses(const Bvh& clip) {
  WorldPoses world = forward_kinematics(clip);
  const double metres = guess_scene_units(clip.skeleton, UpAxis::Y).metres_per_unit;
  for (Eigen::Vector3d& p : world.positions) p *= metres;
  return world;
}

// Side by side as `bvhtok video` lays them out (data-spec/video.md): clip i's first-frame root at
// x = (i - (n-1)/2) * slot, z = 0, slot = the widest clip's x extent + 0.5 m; figures with legs stand on the floor.
std::vector<Placement> lay_out(const std::vector<WebPlayerClip>& clips) {
  std::vector<WorldPoses> poses;
  double widest = 0;
  for (const WebPlayerClip& c : clips) {
    poses.push_back(scene_poses(c.clip));
    double low = 0, high = 0;
    for (const Eigen::Vector3d& p : poses.back().positions) {
      low = std::min(low, p.x() - poses.back().positions[0].x());
      high = std::max(high, p.x() - poses.back().positions[0].x());
    }
    widest = std::max(widest, high - low);
  }
  const double slot = widest + 0.5;
  std::vector<Placement> placements;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const WorldPoses& world = poses[i];
    const Eigen::Vector3d start = world.positions[0];
    Placement p;
    const double x = (static_cast<double>(i) - (static_cast<double>(clips.size()) - 1) / 2) * slot;
    p.offset = Eigen::Vector3d(x - start.x(), standing_lift(clips[i].clip.skeleton, world), -start.z());
    p.low = p.high = world.positions[0] + p.offset;
    for (const Eigen::Vector3d& q : world.positions) {
      p.low = p.low.cwiseMin(q + p.offset);
      p.high = p.high.cwiseMax(q + p.offset);
    }
    const double height = rest_height(clips[i].clip.skeleton, UpAxis::Y) * guess_scene_units(clips[i].clip.skeleton, UpAxis::Y).metres_per_unit;
    p.low -= height * Eigen::Vector3d(0.06, 0.04, 0.06);
    p.high += height * Eigen::Vector3d(0.06, 0.12, 0.06);
    placements.push_back(p);
  }
  return placements;
}

nlohmann::json vector_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Text that is safe inside <script>...</script>: "</" never appears (JSON allows "<\/").
std::string script_safe(std::string text) {
  for (std::size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) text.replace(at, 2, "<\\/");
  return text;
}

std::string escape_html(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string seconds_text(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g s", seconds);
  return text;
}

const char* kStyle =
    "html,body{margin:0;height:100%;overflow:hidden;font:14px system-ui,sans-serif;background:#f4f5f7;color:#1c1d20}"
    "#stage{position:absolute;left:0;right:0;top:0;bottom:44px}#stage canvas{display:block;width:100%;height:100%}"
    "#bar{position:absolute;left:0;right:0;bottom:0;height:44px;display:flex;gap:10px;align-items:center;padding:0 12px;"
    "box-sizing:border-box;background:#ffffff;border-top:1px solid #d9dbe0}#scrub{flex:1}"
    "#time{font-variant-numeric:tabular-nums;min-width:150px}#hint{color:#777;font-size:12px}"
    ".label{position:absolute;transform:translate(-50%,-100%);padding:2px 6px;font-size:13px;color:#1c1d20;"
    "background:rgba(255,255,255,.75);border-radius:4px;white-space:nowrap;pointer-events:none}"
    "#caption{position:absolute;left:50%;bottom:64px;transform:translateX(-50%);max-width:80%;padding:6px 14px;"
    "font-size:22px;color:#fff;background:rgba(20,20,24,.72);border-radius:6px;text-align:center;pointer-events:none}"
    "#caption:empty{display:none}#message{position:absolute;left:12px;top:10px;color:#a33}";

const char* kBody =
    "<div id=\"stage\"></div><div id=\"caption\"></div><div id=\"message\"></div>\n"
    "<div id=\"bar\"><button id=\"play\">play</button><input id=\"scrub\" type=\"range\" min=\"0\" value=\"0\" step=\"1\">"
    "<select id=\"speed\"><option value=\"0.25\">0.25x</option><option value=\"0.5\">0.5x</option>"
    "<option value=\"1\" selected>1x</option><option value=\"2\">2x</option></select><span id=\"time\"></span>"
    "<span id=\"hint\">drag: orbit, right-drag: pan, wheel: zoom, space: play/pause, arrows: step</span></div>\n";

}  // namespace

Expected<std::string> web_player_page(const std::vector<WebPlayerClip>& clips, const WebPlayerOptions& options, WebPlayerReport* report) {
  if (clips.empty()) return general_error("the web player needs at least one clip");
  for (const WebPlayerClip& c : clips)
    if (c.clip.frames < 1) return Error{c.label, 0, 0, "the clip has no frames to play"};
  WebPlayerReport made;
  const std::vector<Placement> placements = lay_out(clips);
  nlohmann::json data;
  data["fps"] = 1.0 / clips[0].clip.frame_time;
  data["yaw"] = options.yaw_degrees;
  data["pitch"] = options.pitch_degrees;
  data["clips"] = nlohmann::json::array();
  Eigen::Vector3d low = placements[0].low, high = placements[0].high;
  double longest = 0;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const WebPlayerClip& c = clips[i];
    GltfExportOptions gltf;
    gltf.quantized_rotations = true;  // half the bytes; three.js reads normalized rotation keys
    Expected<std::string> glb = gltf_bytes(c.clip, true, gltf);
    if (!glb) return Error{c.label, 0, 0, glb.error().message};
    const std::string encoded = base64_encode(*glb);
    made.motion_bytes += encoded.size();
    const double seconds = (c.clip.frames - 1) * c.clip.frame_time;
    longest = std::max(longest, seconds);
    data["clips"].push_back({{"label", utf8_from_mixed(c.label)}, {"glb", encoded}, {"seconds", seconds},
                             {"offset", vector_json(placements[i].offset)}, {"low", vector_json(placements[i].low)},
                             {"high", vector_json(placements[i].high)}});
    low = low.cwiseMin(placements[i].low);
    high = high.cwiseMax(placements[i].high);
  }
  data["low"] = vector_json(low);
  data["high"] = vector_json(high);
  std::string audio_tag;
  double audio_seconds = 0;
  if (options.audio) {
    Expected<std::string> wav = wav_bytes(*options.audio, "the speech");
    if (!wav) return wav.error();
    const std::string encoded = base64_encode(*wav);
    made.audio_bytes = encoded.size();
    audio_seconds = options.audio->duration();
    audio_tag = "<audio id=\"speech\" preload=\"auto\" src=\"data:audio/wav;base64," + encoded + "\"></audio>\n";
  }
  made.seconds = std::max(longest, audio_seconds);
  data["seconds"] = made.seconds;
  for (const WebPlayerClip& c : clips) {
    const double seconds = (c.clip.frames - 1) * c.clip.frame_time;
    if (seconds + c.clip.frame_time < made.seconds)
      made.notes.push_back(c.label + " (" + seconds_text(seconds) + ") is shorter than the page (" + seconds_text(made.seconds) +
                           "): it holds its last pose");
  }
  if (options.audio && audio_seconds + clips[0].clip.frame_time < made.seconds)
    made.notes.push_back("the speech (" + seconds_text(audio_seconds) + ") ends before the motion (" + seconds_text(made.seconds) +
                         "): silence after it");
  data["captions"] = nlohmann::json::array();
  if (options.transcript)
    for (const CaptionCue& cue : caption_cues(*options.transcript)) data["captions"].push_back({cue.start, utf8_from_mixed(cue.text)});
  std::string title = options.title;
  if (title.empty())
    for (const WebPlayerClip& c : clips) title += (title.empty() ? "" : " | ") + c.label;
  std::string page;
  page.reserve(three_js().size() + made.motion_bytes + made.audio_bytes + 200000);
  page += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<meta name=\"generator\" content=\"bvhtok view\">\n<title>";
  page += escape_html(utf8_from_mixed(title));
  page += "</title>\n<style>";
  page += kStyle;
  page += "</style></head>\n<body>\n";
  page += kBody;
  page += audio_tag;
  page += "<script type=\"application/json\" id=\"bvhtok-data\">";
  page += script_safe(json_text(data));
  page += "</script>\n";
  for (std::string_view script : {three_js(), gltf_loader_js(), orbit_controls_js(), player_js()}) {
    page += "<script>\n";
    page += script;
    page += "\n</script>\n";
  }
  page += "</body></html>\n";
  made.bytes = page.size();
  if (report) *report = made;
  return page;
}

Expected<WebPlayerReport> write_web_player(const std::string& path, const std::vector<WebPlayerClip>& clips,
                                           const WebPlayerOptions& options) {
  WebPlayerReport report;
  Expected<std::string> page = web_player_page(clips, options, &report);
  if (!page) return page.error();
  Status written = write_file_atomically(path, *page);
  if (!written) return written.error();
  return report;
}

}  // namespace webplayer
}  // namespace bvhtok
