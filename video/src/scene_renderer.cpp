#include "bvhtok/video/scene_renderer.hpp"

#include <Eigen/Geometry>

#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <dlfcn.h>
#include <link.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

namespace bvhtok {
inline namespace video {

namespace {

constexpr int kSamples = 4;
constexpr int kMaxContacts = 16;
// A contact shadow darkens by 0.45 * exp(-(d / radius)^2): past 2.5 radii that is under 0.1 %, a tenth of an
// 8-bit step, so each shadow is shaded only inside a 16-gon round that circle.
constexpr float kShadowReach = 2.5f;
constexpr int kShadowSides = 16;
// Conservative figure boxes get this many pixels more on every side (a multisample pixel's samples lie inside it).
constexpr int kBoxMargin = 2;

const char* kVersion = "#version 330 core\n";

// Hemisphere light (sky above, warm ground below) plus a key light from the front left, then gamma 2.2.
const char* kLighting = R"(
vec3 lit(vec3 n, vec3 albedo) {
  vec3 sky = vec3(0.95, 0.97, 1.0), ground = vec3(0.45, 0.42, 0.40);
  vec3 key = normalize(vec3(-0.4, 0.8, 0.6));
  vec3 light = 0.55 * mix(ground, sky, 0.5 + 0.5 * n.y) + 0.55 * max(dot(n, key), 0.0) * vec3(1.0, 0.98, 0.95);
  return albedo * light;
}
vec4 display(vec3 c) { return vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0); }
)";

// Skinning: three RGBA32F texels per joint hold the rows of its 3x4 rigid transform. World points under the
// floor (floor_plane . (p, 1) < 0) are cut away, as the opaque floor would hide them.
const char* kFigureVertex = R"(
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec3 colour;
layout(location = 3) in uint joint;
uniform samplerBuffer joints;
uniform mat4 view_projection;
uniform vec4 floor_plane;
out vec3 v_normal;
out vec3 v_colour;
void main() {
  int row = 3 * int(joint);
  vec4 r0 = texelFetch(joints, row), r1 = texelFetch(joints, row + 1), r2 = texelFetch(joints, row + 2);
  vec4 p = vec4(position, 1.0);
  vec3 world = vec3(dot(r0, p), dot(r1, p), dot(r2, p));
  v_normal = vec3(dot(r0.xyz, normal), dot(r1.xyz, normal), dot(r2.xyz, normal));
  v_colour = colour;
  gl_ClipDistance[0] = dot(floor_plane, vec4(world, 1.0));
  gl_Position = view_projection * vec4(world, 1.0);
}
)";

const char* kFigureFragment = R"(
in vec3 v_normal;
in vec3 v_colour;
out vec4 colour;
void main() { colour = display(lit(normalize(v_normal), v_colour)); }
)";

const char* kFloorVertex = R"(
layout(location = 0) in vec3 position;
uniform mat4 view_projection;
out vec3 v_world;
void main() {
  v_world = position;
  gl_Position = view_projection * vec4(position, 1.0);
}
)";

// The floor: soft round shadows under the contacts, fading into the background at its edges.
const char* kFloorFragment = R"(
in vec3 v_world;
uniform vec3 floor_colour;
uniform vec2 contacts[16];
uniform int contact_count;
uniform float shadow_radius;
uniform vec2 floor_centre;
uniform float floor_extent;
uniform vec3 background;
out vec4 colour;
void main() {
  float shade = 1.0;
  for (int i = 0; i < contact_count; ++i) {
    float d = length(v_world.xz - contacts[i]) / shadow_radius;
    shade *= 1.0 - 0.45 * exp(-d * d);
  }
  float edge = clamp(length(v_world.xz - floor_centre) / floor_extent, 0.0, 1.0);
  colour = display(mix(floor_colour * shade, background, smoothstep(0.55, 1.0, edge)));
}
)";

// Marks every loaded OpenGL driver library (Mesa's DRI driver, libgallium, its EGL vendor library, LLVM) as
// never to be unloaded: Mesa 22.3 unloads its driver on eglTerminate while blocks it allocated are still
// referenced from memory it keeps, which LeakSanitizer then reports as leaks of an unknown module.
int keep_driver_loaded(dl_phdr_info* info, std::size_t, void*) {
  const std::string name = info->dlpi_name ? info->dlpi_name : "";
  for (const char* part : {"_dri.so", "libgallium", "libEGL_mesa", "libglapi", "libLLVM"})
    if (name.find(part) != std::string::npos) dlopen(name.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
  return 0;
}

void keep_gl_drivers_loaded() { dl_iterate_phdr(keep_driver_loaded, nullptr); }

std::string egl_error_text() {
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(eglGetError()));
  return code;
}

// Compiles the version line, the lighting functions and `body` as one shader.
Expected<GLuint> compile(GLenum kind, const char* body) {
  const GLuint shader = glCreateShader(kind);
  const char* sources[3] = {kVersion, kLighting, body};
  glShaderSource(shader, 3, sources, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    return general_error(std::string("the OpenGL shader does not compile: ") + log);
  }
  return shader;
}

Expected<GLuint> link(const char* vertex_body, const char* fragment_body) {
  Expected<GLuint> vertex = compile(GL_VERTEX_SHADER, vertex_body);
  if (!vertex) return vertex.error();
  Expected<GLuint> fragment = compile(GL_FRAGMENT_SHADER, fragment_body);
  if (!fragment) {
    glDeleteShader(*vertex);
    return fragment.error();
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, *vertex);
  glAttachShader(program, *fragment);
  glLinkProgram(program);
  glDeleteShader(*vertex);
  glDeleteShader(*fragment);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    glDeleteProgram(program);
    return general_error("the OpenGL shaders do not link");
  }
  return program;
}

GLint uniform(GLuint program, const char* name) { return glGetUniformLocation(program, name); }

// One vertex of a figure's static buffer.
struct FigureVertex {
  float position[3], normal[3], colour[3];
  std::uint32_t joint;  // index into every figure's joints together
};

// Where one joint's vertices lie in the bind pose: a ball (its transform moves it rigidly).
struct JointBall {
  int joint = 0;  // index into every figure's joints together
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  float radius = 0;
};

// Pixels [x0, x1) x [y0, y1) in window coordinates (rows from the bottom).
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

PixelBox united(const PixelBox& a, const PixelBox& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

// Grows the box round NDC points [low, high] by kBoxMargin pixels and clamps it to the picture.
PixelBox pixel_box(const Eigen::Vector2f& low, const Eigen::Vector2f& high, int width, int height) {
  const auto pixel = [](float ndc, int size) { return (std::clamp(ndc, -2.f, 2.f) * 0.5f + 0.5f) * static_cast<float>(size); };
  PixelBox box;
  box.x0 = std::max(0, static_cast<int>(std::floor(pixel(low.x(), width))) - kBoxMargin);
  box.y0 = std::max(0, static_cast<int>(std::floor(pixel(low.y(), height))) - kBoxMargin);
  box.x1 = std::min(width, static_cast<int>(std::ceil(pixel(high.x(), width))) + kBoxMargin);
  box.y1 = std::min(height, static_cast<int>(std::ceil(pixel(high.y(), height))) + kBoxMargin);
  return box;
}

// The pixels that triangles with these corners can cover; the whole picture when one is behind the camera.
PixelBox points_box(const std::vector<Eigen::Vector3f>& points, const Camera3d& camera, int width, int height) {
  if (points.empty()) return {};
  Eigen::Vector2f low = Eigen::Vector2f::Constant(1e30f), high = -low;
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector4f clip = camera.view_projection * p.homogeneous();
    if (clip.w() < 1e-4f) return {0, 0, width, height};
    low = low.cwiseMin(clip.head<2>() / clip.w());
    high = high.cwiseMax(clip.head<2>() / clip.w());
  }
  return pixel_box(low, high, width, height);
}

// The balls of every joint of `mesh`, its joint indices moved by `first_joint`.
std::vector<JointBall> joint_balls(const SkinnedMesh& mesh, int first_joint) {
  int joints = 0;
  for (std::uint16_t j : mesh.joints) joints = std::max(joints, j + 1);
  std::vector<Eigen::Vector3f> low(static_cast<std::size_t>(joints), Eigen::Vector3f::Constant(1e30f)), high(low.size(), -low[0]);
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    low[mesh.joints[v]] = low[mesh.joints[v]].cwiseMin(mesh.positions[v]);
    high[mesh.joints[v]] = high[mesh.joints[v]].cwiseMax(mesh.positions[v]);
  }
  std::vector<JointBall> balls;
  for (int j = 0; j < joints; ++j) {
    const std::size_t i = static_cast<std::size_t>(j);
    if (low[i].x() > high[i].x()) continue;  // no vertex follows this joint
    balls.push_back({first_joint + j, (low[i] + high[i]) / 2, (high[i] - low[i]).norm() / 2});
  }
  return balls;
}

// The pixels the balls, moved by their joints' transforms (`rows`: three vec4 rows per joint), can cover; the
// whole picture when one reaches behind the camera.
PixelBox ball_box(const std::vector<JointBall>& balls, const std::vector<float>& rows, const Camera3d& camera, int width, int height) {
  std::vector<Eigen::Vector3f> corners;
  corners.reserve(balls.size() * 8);
  for (const JointBall& ball : balls) {
    const Eigen::Map<const Eigen::Matrix<float, 4, 3>> m(&rows[static_cast<std::size_t>(ball.joint) * 12]);
    const Eigen::Vector3f centre = m.transpose() * ball.centre.homogeneous();
    for (int corner = 0; corner < 8; ++corner)
      corners.push_back(centre + ball.radius * Eigen::Vector3f((corner & 1) ? 1.f : -1.f, (corner & 2) ? 1.f : -1.f, (corner & 4) ? 1.f : -1.f));
  }
  return points_box(corners, camera, width, height);
}

// Two triangles facing up covering [x0, x1] x [z0, z1] at height y.
void add_floor_square(std::vector<Eigen::Vector3f>& out, float y, float x0, float x1, float z0, float z1) {
  for (const Eigen::Vector3f& p : {Eigen::Vector3f(x0, y, z0), Eigen::Vector3f(x0, y, z1), Eigen::Vector3f(x1, y, z1), Eigen::Vector3f(x0, y, z0),
                                   Eigen::Vector3f(x1, y, z1), Eigen::Vector3f(x1, y, z0)})
    out.push_back(p);
}

// Triangles facing up covering the disc of `radius` round `centre` (x, z) at height y: a regular polygon of
// kShadowSides round it.
void add_floor_disc(std::vector<Eigen::Vector3f>& out, float y, const Eigen::Vector2f& centre, float radius) {
  constexpr float kTurn = 6.28318531f / kShadowSides;
  const float outer = radius / std::cos(kTurn / 2);  // the polygon's corners, so that its sides touch the circle
  const auto corner = [&](int k) {
    return Eigen::Vector3f(centre.x() + outer * std::cos(kTurn * static_cast<float>(k)), y, centre.y() + outer * std::sin(kTurn * static_cast<float>(k)));
  };
  for (int k = 0; k < kShadowSides; ++k) {  // counter-clockwise seen from above, as the floor square
    out.push_back(Eigen::Vector3f(centre.x(), y, centre.y()));
    out.push_back(corner(k + 1));
    out.push_back(corner(k));
  }
}

// What the cached floor image depends on.
struct FloorKey {
  Eigen::Matrix4f view_projection = Eigen::Matrix4f::Zero();
  float y = 0, half_extent = 0, centre_x = 0, centre_z = 0;
  bool operator==(const FloorKey& o) const {
    return view_projection == o.view_projection && y == o.y && half_extent == o.half_extent && centre_x == o.centre_x && centre_z == o.centre_z;
  }
};

const Eigen::Vector3f kBackground(0.93f, 0.94f, 0.96f);
const Eigen::Vector3f kFloorColour(0.80f, 0.80f, 0.82f);

}  // namespace

struct SceneRenderer::State {
  int width = 0, height = 0;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  GLuint figure_program = 0, floor_program = 0;
  GLuint figure_vao = 0, floor_vao = 0, figure_buffer = 0, floor_buffer = 0, joint_buffer = 0, joint_texture = 0;
  GLuint multisampled = 0, resolved = 0, floor_image = 0;
  GLuint renderbuffers[4] = {0, 0, 0, 0};  // multisampled colour and depth, resolved colour, floor image colour
  GLsizei figure_vertices = 0;
  std::vector<int> first_joints;  // per figure, where its joints start
  int joint_count = 0;            // all figures' together
  std::vector<JointBall> balls;
  std::vector<float> joint_rows;  // per joint three vec4 rows, per frame
  std::optional<FloorKey> floor_drawn;
  std::vector<std::uint8_t> floor_pixels;  // floor_image as RGB, rows top to bottom
  std::string name;
  std::vector<std::uint8_t> rows;          // what glReadPixels gives, rows bottom to top

  ~State() {
    if (context != EGL_NO_CONTEXT) {
      eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context);
      const GLuint buffers[3] = {figure_buffer, floor_buffer, joint_buffer};
      glDeleteBuffers(3, buffers);
      glDeleteTextures(1, &joint_texture);
      const GLuint vaos[2] = {figure_vao, floor_vao};
      glDeleteVertexArrays(2, vaos);
      glDeleteProgram(figure_program);
      glDeleteProgram(floor_program);
      const GLuint framebuffers[3] = {multisampled, resolved, floor_image};
      glDeleteFramebuffers(3, framebuffers);
      glDeleteRenderbuffers(4, renderbuffers);
      eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(display, context);
    }
    if (display != EGL_NO_DISPLAY) {
      keep_gl_drivers_loaded();
      eglTerminate(display);  // ends the driver's threads (a live one at exit can break LeakSanitizer's check)
    }
    eglReleaseThread();
  }

  Status open_context() {
    // No shader cache: nothing written into the user's ~/.cache, and no cache thread left running at exit (one
    // breaks LeakSanitizer's exit check); the small shaders compile in milliseconds. A user's setting wins.
    ::setenv("MESA_SHADER_CACHE_DISABLE", "true", 0);
    const auto platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (platform_display) display = platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor))
      return general_error("no EGL display could be opened for offscreen OpenGL (EGL error " + egl_error_text() +
                           "): install Debian's libegl1 and libgl1-mesa-dri (Mesa, with its llvmpipe software renderer)");
    eglBindAPI(EGL_OPENGL_API);
    const EGLint config_attributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint configs = 0;
    eglChooseConfig(display, config_attributes, &config, 1, &configs);
    const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                         EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    context = eglCreateContext(display, configs > 0 ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, context_attributes);
    if (context == EGL_NO_CONTEXT || !eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context))
      return general_error("no OpenGL 3.3 context could be made through EGL (error " + egl_error_text() +
                           "): install Debian's libgl1-mesa-dri");
    name = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    return {};
  }

  // A framebuffer with `colour` (and `depth` when non-zero) attached; true when complete.
  static bool attach(GLuint framebuffer, GLuint colour, GLuint depth) {
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour);
    if (depth) glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    return glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
  }

  Status make_framebuffers() {
    GLint largest = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &largest);
    if (width > largest || height > largest)
      return general_error("the video size " + std::to_string(width) + "x" + std::to_string(height) + " is past this renderer's limit of " +
                           std::to_string(largest) + " pixels a side");
    glGenRenderbuffers(4, renderbuffers);
    const GLenum formats[4] = {GL_RGBA8, GL_DEPTH_COMPONENT24, GL_RGBA8, GL_RGBA8};
    for (int i = 0; i < 4; ++i) {
      glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers[i]);
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, i < 2 ? kSamples : 0, formats[i], width, height);
    }
    GLuint framebuffers[3];
    glGenFramebuffers(3, framebuffers);
    multisampled = framebuffers[0];
    resolved = framebuffers[1];
    floor_image = framebuffers[2];
    if (!attach(multisampled, renderbuffers[0], renderbuffers[1]) || !attach(resolved, renderbuffers[2], 0) ||
        !attach(floor_image, renderbuffers[3], 0))
      return general_error("OpenGL cannot make a " + std::to_string(width) + "x" + std::to_string(height) + " offscreen framebuffer");
    return {};
  }

  Status make_programs() {
    Expected<GLuint> figure = link(kFigureVertex, kFigureFragment);
    if (!figure) return figure.error();
    figure_program = *figure;
    Expected<GLuint> floor = link(kFloorVertex, kFloorFragment);
    if (!floor) return floor.error();
    floor_program = *floor;
    GLuint vaos[2], buffers[3];
    glGenVertexArrays(2, vaos);
    glGenBuffers(3, buffers);
    figure_vao = vaos[0];
    floor_vao = vaos[1];
    figure_buffer = buffers[0];
    floor_buffer = buffers[1];
    joint_buffer = buffers[2];
    glGenTextures(1, &joint_texture);
    glBindTexture(GL_TEXTURE_BUFFER, joint_texture);
    glBindBuffer(GL_TEXTURE_BUFFER, joint_buffer);
    glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, joint_buffer);
    glBindVertexArray(floor_vao);
    glBindBuffer(GL_ARRAY_BUFFER, floor_buffer);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Eigen::Vector3f), nullptr);
    return {};
  }

  // The figures' vertices into the static buffer, their joints numbered one after another.
  Status upload_figures(const std::vector<SkinnedMesh>& figures) {
    std::vector<FigureVertex> vertices;
    first_joints.clear();
    balls.clear();
    joint_count = 0;
    for (const SkinnedMesh& mesh : figures) {
      first_joints.push_back(joint_count);
      const std::vector<JointBall> own = joint_balls(mesh, joint_count);
      balls.insert(balls.end(), own.begin(), own.end());
      int joints = 0;
      for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
        FigureVertex f{};
        std::memcpy(f.position, mesh.positions[v].data(), sizeof f.position);
        std::memcpy(f.normal, mesh.normals[v].data(), sizeof f.normal);
        std::memcpy(f.colour, mesh.colours[v].data(), sizeof f.colour);
        f.joint = static_cast<std::uint32_t>(joint_count + mesh.joints[v]);
        joints = std::max(joints, mesh.joints[v] + 1);
        vertices.push_back(f);
      }
      joint_count += joints;
    }
    GLint texels = 0;
    glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &texels);
    if (3 * static_cast<long>(joint_count) > texels)
      return general_error("the figures have " + std::to_string(joint_count) + " joints, past this renderer's limit of " + std::to_string(texels / 3));
    figure_vertices = static_cast<GLsizei>(vertices.size());
    glBindVertexArray(figure_vao);
    glBindBuffer(GL_ARRAY_BUFFER, figure_buffer);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(FigureVertex)), vertices.data(), GL_STATIC_DRAW);
    for (GLuint a = 0; a < 3; ++a) {
      glEnableVertexAttribArray(a);
      glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, sizeof(FigureVertex), reinterpret_cast<const void*>(a * 3 * sizeof(float)));
    }
    glEnableVertexAttribArray(3);
    glVertexAttribIPointer(3, 1, GL_UNSIGNED_INT, sizeof(FigureVertex), reinterpret_cast<const void*>(offsetof(FigureVertex, joint)));
    return {};
  }

  // The joint transforms as three vec4 rows each, in the order of upload_figures.
  Status pack_poses(const std::vector<std::vector<JointTransform>>& poses) {
    if (poses.size() != first_joints.size())
      return general_error("render: " + std::to_string(poses.size()) + " poses for " + std::to_string(first_joints.size()) + " figures");
    joint_rows.assign(static_cast<std::size_t>(joint_count) * 12, 0.0f);
    for (std::size_t f = 0; f < poses.size(); ++f) {
      const int joints = (f + 1 < first_joints.size() ? first_joints[f + 1] : joint_count) - first_joints[f];
      if (static_cast<int>(poses[f].size()) < joints)
        return general_error("render: figure " + std::to_string(f) + " has " + std::to_string(joints) + " joints, its pose " +
                             std::to_string(poses[f].size()));
      for (int j = 0; j < joints; ++j) {
        float* row = &joint_rows[static_cast<std::size_t>(first_joints[f] + j) * 12];
        Eigen::Map<Eigen::Matrix<float, 4, 3>> rows_of(row);
        rows_of = poses[f][static_cast<std::size_t>(j)].transpose();
      }
    }
    return {};
  }

  void set_floor_uniforms(const Camera3d& camera, const Floor& floor, bool shadows) {
    glUseProgram(floor_program);
    glUniformMatrix4fv(uniform(floor_program, "view_projection"), 1, GL_FALSE, camera.view_projection.data());
    const int contacts = shadows ? std::min<int>(static_cast<int>(floor.contacts.size()), kMaxContacts) : 0;
    if (contacts > 0) glUniform2fv(uniform(floor_program, "contacts"), contacts, floor.contacts[0].data());
    glUniform1i(uniform(floor_program, "contact_count"), contacts);
    glUniform1f(uniform(floor_program, "shadow_radius"), floor.shadow_radius);
    glUniform2f(uniform(floor_program, "floor_centre"), floor.centre.x(), floor.centre.y());
    glUniform1f(uniform(floor_program, "floor_extent"), floor.half_extent);
    glUniform3fv(uniform(floor_program, "background"), 1, kBackground.data());
    glUniform3fv(uniform(floor_program, "floor_colour"), 1, kFloorColour.data());
  }

  void draw_floor_squares(const std::vector<Eigen::Vector3f>& corners) {
    glBindVertexArray(floor_vao);
    glBindBuffer(GL_ARRAY_BUFFER, floor_buffer);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(corners.size() * sizeof(Eigen::Vector3f)), corners.data(), GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(corners.size()));
  }

  // The floor without shadows over the background, into floor_image and floor_pixels; redrawn only when the
  // camera or the floor moved.
  void draw_floor_image(const Camera3d& camera, const Floor& floor) {
    const FloorKey key{camera.view_projection, floor.y, floor.half_extent, floor.centre.x(), floor.centre.y()};
    if (floor_drawn && *floor_drawn == key) return;
    glBindFramebuffer(GL_FRAMEBUFFER, floor_image);
    const Eigen::Vector3f clear = kBackground.array().pow(1.0f / 2.2f);
    glClearColor(clear.x(), clear.y(), clear.z(), 1);
    glClear(GL_COLOR_BUFFER_BIT);
    set_floor_uniforms(camera, floor, false);
    std::vector<Eigen::Vector3f> corners;
    const float e = floor.half_extent, cx = floor.centre.x(), cz = floor.centre.y();
    add_floor_square(corners, floor.y, cx - e, cx + e, cz - e, cz + e);
    draw_floor_squares(corners);
    floor_pixels.assign(static_cast<std::size_t>(width) * height * 3, 0);
    read_rows(floor_image, {0, 0, width, height}, floor_pixels);
    floor_drawn = key;
  }

  // Triangles round each contact where its shadow shows: a 16-gon round the circle of kShadowReach radii, or,
  // where that circle crosses the floor's edge, the square round it cut to the floor.
  static std::vector<Eigen::Vector3f> shadow_squares(const Floor& floor) {
    std::vector<Eigen::Vector3f> corners;
    const float e = floor.half_extent, cx = floor.centre.x(), cz = floor.centre.y(), reach = kShadowReach * floor.shadow_radius;
    const int contacts = std::min<int>(static_cast<int>(floor.contacts.size()), kMaxContacts);
    for (int i = 0; i < contacts; ++i) {
      const Eigen::Vector2f& c = floor.contacts[static_cast<std::size_t>(i)];
      const float x0 = std::max(cx - e, c.x() - reach), x1 = std::min(cx + e, c.x() + reach);
      const float z0 = std::max(cz - e, c.y() - reach), z1 = std::min(cz + e, c.y() + reach);
      if (x1 - x0 == 2 * reach && z1 - z0 == 2 * reach)
        add_floor_disc(corners, floor.y, c, reach);
      else if (x0 < x1 && z0 < z1)
        add_floor_square(corners, floor.y, x0, x1, z0, z1);
    }
    return corners;
  }

  // The cached floor into `resolved` inside `box`, then the floor again, shadows and all, in `squares`.
  void draw_shadows(const Camera3d& camera, const Floor& floor, const std::vector<Eigen::Vector3f>& squares, const PixelBox& box) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, floor_image);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolved);
    glBlitFramebuffer(box.x0, box.y0, box.x1, box.y1, box.x0, box.y0, box.x1, box.y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    if (squares.empty()) return;
    glBindFramebuffer(GL_FRAMEBUFFER, resolved);
    set_floor_uniforms(camera, floor, true);
    draw_floor_squares(squares);
  }

  // The figures, 4x multisampled inside `box` (where they can be): that part of `resolved` is copied into the
  // multisampled buffer, the figures drawn over it, and the result resolved back.
  void draw_figures(const Camera3d& camera, const Floor& floor, const PixelBox& box) {
    if (box.empty() || figure_vertices == 0) return;
    glBindBuffer(GL_TEXTURE_BUFFER, joint_buffer);
    glBufferData(GL_TEXTURE_BUFFER, static_cast<GLsizeiptr>(joint_rows.size() * sizeof(float)), joint_rows.data(), GL_STREAM_DRAW);
    glEnable(GL_SCISSOR_TEST);
    glScissor(box.x0, box.y0, box.x1 - box.x0, box.y1 - box.y0);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, resolved);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, multisampled);
    glBlitFramebuffer(box.x0, box.y0, box.x1, box.y1, box.x0, box.y0, box.x1, box.y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, multisampled);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    // Seen from above, the floor hides what is under it; seen from below it is culled (it faces up) and hides nothing.
    const bool above = camera.eye.y() > floor.y;
    if (above) glEnable(GL_CLIP_DISTANCE0);
    glUseProgram(figure_program);
    glUniformMatrix4fv(uniform(figure_program, "view_projection"), 1, GL_FALSE, camera.view_projection.data());
    glUniform4f(uniform(figure_program, "floor_plane"), 0, 1, 0, -floor.y);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_BUFFER, joint_texture);
    glUniform1i(uniform(figure_program, "joints"), 0);
    glBindVertexArray(figure_vao);
    glDrawArrays(GL_TRIANGLES, 0, figure_vertices);
    glDisable(GL_CLIP_DISTANCE0);
    glDisable(GL_DEPTH_TEST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, multisampled);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolved);
    glBlitFramebuffer(box.x0, box.y0, box.x1, box.y1, box.x0, box.y0, box.x1, box.y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glDisable(GL_SCISSOR_TEST);
  }

  // `box` of `framebuffer` into `image` (width x height RGB, rows top to bottom; the rest left as it is).
  void read_rows(GLuint framebuffer, const PixelBox& box, std::vector<std::uint8_t>& image) {
    if (box.empty()) return;
    const int w = box.x1 - box.x0, h = box.y1 - box.y0;
    glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    rows.resize(static_cast<std::size_t>(w) * h * 3);
    glReadPixels(box.x0, box.y0, w, h, GL_RGB, GL_UNSIGNED_BYTE, rows.data());
    const std::size_t span = static_cast<std::size_t>(w) * 3;
    for (int y = 0; y < h; ++y)  // OpenGL's rows run bottom to top
      std::memcpy(&image[(static_cast<std::size_t>(height - 1 - box.y0 - y) * width + box.x0) * 3], &rows[static_cast<std::size_t>(y) * span], span);
  }

  // The frame: the cached floor's pixels with `box` (all that changed) read back over them.
  Status read_back(const PixelBox& box, preview::Image& out) {
    out.width = width;
    out.height = height;
    out.pixels = floor_pixels;
    read_rows(resolved, box, out.pixels);
    if (glGetError() != GL_NO_ERROR) return general_error("OpenGL failed drawing a frame");
    return {};
  }
};

SceneRenderer::SceneRenderer(std::unique_ptr<State> state) : state_(std::move(state)) {}
SceneRenderer::SceneRenderer(SceneRenderer&&) noexcept = default;
SceneRenderer& SceneRenderer::operator=(SceneRenderer&&) noexcept = default;
SceneRenderer::~SceneRenderer() = default;

Expected<SceneRenderer> SceneRenderer::create(int width, int height) {
  auto s = std::make_unique<State>();
  s->width = width;
  s->height = height;
  if (Status ok = s->open_context(); !ok) return ok.error();
  if (Status ok = s->make_framebuffers(); !ok) return ok.error();
  if (Status ok = s->make_programs(); !ok) return ok.error();
  return SceneRenderer(std::move(s));
}

const std::string& SceneRenderer::renderer_name() const { return state_->name; }

Status SceneRenderer::set_figures(const std::vector<SkinnedMesh>& figures) {
  State& s = *state_;
  eglMakeCurrent(s.display, EGL_NO_SURFACE, EGL_NO_SURFACE, s.context);
  return s.upload_figures(figures);
}

Status SceneRenderer::render(const std::vector<std::vector<JointTransform>>& poses, const Camera3d& camera, const Floor& floor,
                             preview::Image& out) {
  State& s = *state_;
  eglMakeCurrent(s.display, EGL_NO_SURFACE, EGL_NO_SURFACE, s.context);
  if (Status packed = s.pack_poses(poses); !packed) return packed;
  glViewport(0, 0, s.width, s.height);
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_CULL_FACE);
  s.draw_floor_image(camera, floor);
  // Only what the shadows and the figures can cover is drawn and read back; the rest is the cached floor.
  const std::vector<Eigen::Vector3f> squares = State::shadow_squares(floor);
  const PixelBox figures = ball_box(s.balls, s.joint_rows, camera, s.width, s.height);
  const PixelBox changed = united(points_box(squares, camera, s.width, s.height), s.figure_vertices > 0 ? figures : PixelBox{});
  if (!changed.empty()) {
    s.draw_shadows(camera, floor, squares, changed);
    s.draw_figures(camera, floor, figures);
  }
  return s.read_back(changed, out);
}

}  // namespace video
}  // namespace bvhtok
