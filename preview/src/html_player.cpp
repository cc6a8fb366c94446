#include "bvhtok/preview/html_player.hpp"
#include "bvhtok/base/json_text.hpp"
#include "bvhtok/base/utf8.hpp"

#include <nlohmann/json.hpp>

#include <cstring>

#include "bvhtok/base/files.hpp"

namespace bvhtok::preview {

namespace {

std::string base64(const std::vector<float>& values) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string bytes(values.size() * sizeof(float), '\0');
  std::memcpy(bytes.data(), values.data(), bytes.size());  // little-endian, as Float32Array reads it
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 3; ++k) v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? digits[(v >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

// The page's script: decodes the clips, draws each frame, wires the controls. Also sets
// document.body.dataset.ready ("clips=N frames=F") once the first frame is drawn (tests read it).
const char* kScript = R"JS(
const data = JSON.parse(document.getElementById('motion').textContent);
const canvas = document.getElementById('view'), g = canvas.getContext('2d');
const play = document.getElementById('play'), scrub = document.getElementById('scrub');
const speed = document.getElementById('speed'), label = document.getElementById('time');
const clips = data.clips.map(c => {
  const raw = atob(c.positions), bytes = new Uint8Array(raw.length);
  for (let i = 0; i < raw.length; ++i) bytes[i] = raw.charCodeAt(i);
  return Object.assign(c, {p: new Float32Array(bytes.buffer)});
});
const frames = Math.max(...clips.map(c => c.frames));
scrub.max = frames - 1;
// Scene bounds (for framing) and the horizontal spacing of several clips.
let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (const c of clips) for (let i = 0; i < c.p.length; i += 3)
  for (let k = 0; k < 3; ++k) { lo[k] = Math.min(lo[k], c.p[i + k]); hi[k] = Math.max(hi[k], c.p[i + k]); }
const size = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-6);
const spacing = size * 1.1, centre = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
let yaw = data.yaw * Math.PI / 180, pitch = data.pitch * Math.PI / 180, zoom = 1;
let frame = 0, playing = true, last = null;
function project(x, y, z) {
  const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
  const rx = cy * x - sy * z, rz = sy * x + cy * z;            // turn about +Y
  const ry = cp * y + sp * rz, depth = -sp * y + cp * rz;      // then tilt
  const distance = size * 2.5, f = Math.min(canvas.width, canvas.height) * 0.9 * zoom * distance / size;
  const s = f / Math.max(distance - depth, size * 0.1);
  return [canvas.width / 2 + rx * s, canvas.height / 2 - ry * s];
}
function draw() {
  g.fillStyle = '#fafaf8'; g.fillRect(0, 0, canvas.width, canvas.height);
  // Ground grid at the lowest point.
  g.strokeStyle = '#cdd0d4'; g.lineWidth = 1;
  const width = spacing * clips.length, half = width / 2 + size / 2;
  for (let i = -5; i <= 5; ++i) {
    const t = i / 5;
    let a = project(t * half, lo[1] - centre[1], -half), b = project(t * half, lo[1] - centre[1], half);
    g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke();
    a = project(-half, lo[1] - centre[1], t * half); b = project(half, lo[1] - centre[1], t * half);
    g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke();
  }
  clips.forEach((c, ci) => {
    const f = Math.min(frame, c.frames - 1), shift = (ci - (clips.length - 1) / 2) * spacing;
    const at = j => { const i = (f * c.parents.length + j) * 3;
      return project(c.p[i] - centre[0] + shift, c.p[i + 1] - centre[1], c.p[i + 2] - centre[2]); };
    g.lineWidth = 2.5; g.lineCap = 'round';
    c.parents.forEach((parent, j) => {
      if (parent < 0) return;
      const a = at(parent), b = at(j);
      g.strokeStyle = data.colours[c.sides[j]];
      g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke();
    });
    if (c.name) {
      g.fillStyle = '#141414'; g.font = '13px sans-serif'; g.textAlign = 'center';
      g.fillText(c.name, project(shift, hi[1] - centre[1], 0)[0], 18);
    }
  });
  label.textContent = 'frame ' + frame + ' / ' + (frames - 1) + '  ' + (frame / data.fps).toFixed(2) + ' s';
  scrub.value = frame;
}
function tick(now) {
  if (playing && last !== null) frame = (frame + Math.max(1, Math.round((now - last) / 1000 * data.fps * speed.value))) % frames;
  if (playing) last = now; else last = null;
  draw();
  requestAnimationFrame(tick);
}
play.onclick = () => { playing = !playing; play.textContent = playing ? 'pause' : 'play'; };
scrub.oninput = () => { frame = Number(scrub.value); playing = false; play.textContent = 'play'; draw(); };
document.addEventListener('keydown', e => { if (e.key === ' ') { e.preventDefault(); play.onclick(); } });
let drag = null;
canvas.onmousedown = e => { drag = [e.clientX, e.clientY]; };
window.onmouseup = () => { drag = null; };
window.onmousemove = e => {
  if (!drag) return;
  yaw += (e.clientX - drag[0]) * 0.01;
  pitch = Math.max(-1.5, Math.min(1.5, pitch + (e.clientY - drag[1]) * 0.01));
  drag = [e.clientX, e.clientY]; draw();
};
canvas.onwheel = e => { e.preventDefault(); zoom *= Math.exp(-e.deltaY * 0.001); draw(); };
draw();
document.body.dataset.ready = 'clips=' + clips.length + ' frames=' + frames;
requestAnimationFrame(tick);
)JS";

std::string hex(const Rgb& c) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", c.r, c.g, c.b);
  return text;
}

std::string escape_html(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}

}  // namespace

std::string html_player(const std::vector<Clip>& clips, const std::string& title) {
  nlohmann::json data;
  const Colours& colours = default_colours();
  data["fps"] = clips.empty() || clips[0].frame_time <= 0 ? 30.0 : 1.0 / clips[0].frame_time;
  data["yaw"] = 0;
  data["pitch"] = 10;
  data["colours"] = {hex(colours.centre), hex(colours.left), hex(colours.right)};
  data["clips"] = nlohmann::json::array();
  for (const Clip& clip : clips) {
    std::vector<int> parents, sides;
    for (int n = 0; n < clip.skeleton.size(); ++n) {
      parents.push_back(clip.skeleton.node(n).parent);
      sides.push_back(static_cast<int>(clip.sides[static_cast<std::size_t>(n)]));
    }
    std::vector<float> positions;
    positions.reserve(clip.world.positions.size() * 3);
    for (const Eigen::Vector3d& p : clip.world.positions)
      for (int k = 0; k < 3; ++k) positions.push_back(static_cast<float>(p[k]));
    data["clips"].push_back(
        {{"name", utf8_from_mixed(clip.name)}, {"frames", clip.world.frames}, {"parents", parents}, {"sides", sides}, {"positions", base64(positions)}});
  }
  // JSON inside <script>: "</" must not appear (a name could hold it).
  std::string json = json_text(data);
  for (std::size_t at = json.find("</"); at != std::string::npos; at = json.find("</", at + 3)) json.replace(at, 2, "<\\/");
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + escape_html(utf8_from_mixed(title)) +
         "</title>\n<style>body{margin:0;font:14px sans-serif;background:#fafaf8}#bar{display:flex;gap:10px;"
         "align-items:center;padding:6px 10px}#scrub{flex:1}canvas{display:block;width:100vw;height:calc(100vh - 40px)}"
         "</style></head>\n<body>\n<div id=\"bar\"><button id=\"play\">pause</button><input id=\"scrub\" type=\"range\" "
         "min=\"0\" value=\"0\"><select id=\"speed\"><option value=\"0.25\">0.25x</option><option value=\"0.5\">0.5x"
         "</option><option value=\"1\" selected>1x</option><option value=\"2\">2x</option></select><span id=\"time\">"
         "</span><span style=\"color:#777\">drag: orbit, wheel: zoom, space: play/pause</span></div>\n"
         "<canvas id=\"view\" width=\"960\" height=\"640\"></canvas>\n<script type=\"application/json\" id=\"motion\">" +
         json + "</script>\n<script>" + kScript + "</script>\n</body></html>\n";
}

Status write_html_player(const std::string& path, const std::vector<Clip>& clips, const std::string& title) {
  return write_file_atomically(path, html_player(clips, title));
}

}  // namespace bvhtok::preview
