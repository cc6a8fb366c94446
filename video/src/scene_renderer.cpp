#include "bvhtok/video/scene_renderer.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <dlfcn.h>
#include <link.h>

#include <cstdlib>
#include <cstring>
#include <string>

namespace bvhtok {
inline namespace video {

namespace {

constexpr int kSamples = 4;
constexpr int kMaxContacts = 16;

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec3 colour;
uniform mat4 view_projection;
out vec3 v_normal;
out vec3 v_colour;
out vec3 v_world;
void main() {
  v_normal = normal;
  v_colour = colour;
  v_world = position;
  gl_Position = view_projection * vec4(position, 1.0);
}
)";

// Hemisphere light (sky above, warm ground below) plus a key light from the front left; the floor gets soft
// round shadows under the figures and fades into the background at its edges.
const char* kFragmentShader = R"(#version 330 core
in vec3 v_normal;
in vec3 v_colour;
in vec3 v_world;
uniform int is_floor;
uniform vec2 contacts[16];
uniform int contact_count;
uniform float shadow_radius;
uniform vec2 floor_centre;
uniform float floor_extent;
uniform vec3 background;
out vec4 colour;
void main() {
  vec3 n = normalize(v_normal);
  vec3 sky = vec3(0.95, 0.97, 1.0), ground = vec3(0.45, 0.42, 0.40);
  vec3 key = normalize(vec3(-0.4, 0.8, 0.6));
  vec3 light = 0.55 * mix(ground, sky, 0.5 + 0.5 * n.y) + 0.55 * max(dot(n, key), 0.0) * vec3(1.0, 0.98, 0.95);
  vec3 c = v_colour * light;
  if (is_floor == 1) {
    float shade = 1.0;
    for (int i = 0; i < contact_count; ++i) {
      float d = length(v_world.xz - contacts[i]) / shadow_radius;
      shade *= 1.0 - 0.45 * exp(-d * d);
    }
    float edge = clamp(length(v_world.xz - floor_centre) / floor_extent, 0.0, 1.0);
    c = mix(v_colour * shade, background, smoothstep(0.55, 1.0, edge));
  }
  colour = vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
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

Expected<GLuint> compile(GLenum kind, const char* source) {
  const GLuint shader = glCreateShader(kind);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    return general_error(std::string("the OpenGL shader does not compile: ") + log);
  }
  return shader;
}

}  // namespace

struct SceneRenderer::State {
  int width = 0, height = 0;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  GLuint program = 0, vao = 0, buffers[3] = {0, 0, 0};
  GLuint multisampled = 0, resolved = 0, colour_ms = 0, depth_ms = 0, colour = 0;
  std::string name;
  std::vector<std::uint8_t> rows;

  ~State() {
    if (context != EGL_NO_CONTEXT) {
      eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context);
      glDeleteBuffers(3, buffers);
      glDeleteVertexArrays(1, &vao);
      glDeleteProgram(program);
      glDeleteFramebuffers(1, &multisampled);
      glDeleteFramebuffers(1, &resolved);
      const GLuint renderbuffers[3] = {colour_ms, depth_ms, colour};
      glDeleteRenderbuffers(3, renderbuffers);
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
    // breaks LeakSanitizer's exit check); two small shaders compile in milliseconds. A user's setting wins.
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

  Status make_framebuffers() {
    GLint largest = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &largest);
    if (width > largest || height > largest)
      return general_error("the video size " + std::to_string(width) + "x" + std::to_string(height) + " is past this renderer's limit of " +
                           std::to_string(largest) + " pixels a side");
    GLuint renderbuffers[3];
    glGenRenderbuffers(3, renderbuffers);
    colour_ms = renderbuffers[0];
    depth_ms = renderbuffers[1];
    colour = renderbuffers[2];
    glBindRenderbuffer(GL_RENDERBUFFER, colour_ms);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_RGBA8, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_ms);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_DEPTH_COMPONENT24, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, colour);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glGenFramebuffers(1, &multisampled);
    glBindFramebuffer(GL_FRAMEBUFFER, multisampled);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_ms);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_ms);
    const GLenum ms_status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glGenFramebuffers(1, &resolved);
    glBindFramebuffer(GL_FRAMEBUFFER, resolved);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour);
    if (ms_status != GL_FRAMEBUFFER_COMPLETE || glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return general_error("OpenGL cannot make a " + std::to_string(width) + "x" + std::to_string(height) + " offscreen framebuffer");
    return {};
  }

  Status make_program() {
    Expected<GLuint> vertex = compile(GL_VERTEX_SHADER, kVertexShader);
    if (!vertex) return vertex.error();
    Expected<GLuint> fragment = compile(GL_FRAGMENT_SHADER, kFragmentShader);
    if (!fragment) return fragment.error();
    program = glCreateProgram();
    glAttachShader(program, *vertex);
    glAttachShader(program, *fragment);
    glLinkProgram(program);
    glDeleteShader(*vertex);
    glDeleteShader(*fragment);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) return general_error("the OpenGL shaders do not link");
    glGenVertexArrays(1, &vao);
    glGenBuffers(3, buffers);
    return {};
  }

  void upload(const ColouredMesh& mesh) {
    glBindVertexArray(vao);
    const std::vector<Eigen::Vector3f>* arrays[3] = {&mesh.positions, &mesh.normals, &mesh.colours};
    for (GLuint a = 0; a < 3; ++a) {
      glBindBuffer(GL_ARRAY_BUFFER, buffers[a]);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(arrays[a]->size() * sizeof(Eigen::Vector3f)), arrays[a]->data(), GL_STREAM_DRAW);
      glEnableVertexAttribArray(a);
      glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, sizeof(Eigen::Vector3f), nullptr);
    }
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
  if (Status ok = s->make_program(); !ok) return ok.error();
  return SceneRenderer(std::move(s));
}

const std::string& SceneRenderer::renderer_name() const { return state_->name; }

Status SceneRenderer::render(const std::vector<ColouredMesh>& meshes, const Camera3d& camera, const Floor& floor, preview::Image& out) {
  State& s = *state_;
  eglMakeCurrent(s.display, EGL_NO_SURFACE, EGL_NO_SURFACE, s.context);
  const Eigen::Vector3f background(0.93f, 0.94f, 0.96f);
  glBindFramebuffer(GL_FRAMEBUFFER, s.multisampled);
  glViewport(0, 0, s.width, s.height);
  const Eigen::Vector3f clear = background.array().pow(1.0f / 2.2f);
  glClearColor(clear.x(), clear.y(), clear.z(), 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_CULL_FACE);
  glUseProgram(s.program);
  glUniformMatrix4fv(glGetUniformLocation(s.program, "view_projection"), 1, GL_FALSE, camera.view_projection.data());
  const int contacts = std::min<int>(static_cast<int>(floor.contacts.size()), kMaxContacts);
  glUniform2fv(glGetUniformLocation(s.program, "contacts"), contacts, floor.contacts.empty() ? nullptr : floor.contacts[0].data());
  glUniform1i(glGetUniformLocation(s.program, "contact_count"), contacts);
  glUniform1f(glGetUniformLocation(s.program, "shadow_radius"), floor.shadow_radius);
  glUniform2f(glGetUniformLocation(s.program, "floor_centre"), floor.centre.x(), floor.centre.y());
  glUniform1f(glGetUniformLocation(s.program, "floor_extent"), floor.half_extent);
  glUniform3f(glGetUniformLocation(s.program, "background"), background.x(), background.y(), background.z());

  // The floor: two triangles facing up.
  ColouredMesh ground;
  const float e = floor.half_extent, cx = floor.centre.x(), cz = floor.centre.y();
  for (const Eigen::Vector3f& p : {Eigen::Vector3f(cx - e, floor.y, cz - e), Eigen::Vector3f(cx - e, floor.y, cz + e),
                                   Eigen::Vector3f(cx + e, floor.y, cz + e), Eigen::Vector3f(cx - e, floor.y, cz - e),
                                   Eigen::Vector3f(cx + e, floor.y, cz + e), Eigen::Vector3f(cx + e, floor.y, cz - e)}) {
    ground.positions.push_back(p);
    ground.normals.emplace_back(0, 1, 0);
    ground.colours.emplace_back(0.80f, 0.80f, 0.82f);
  }
  glUniform1i(glGetUniformLocation(s.program, "is_floor"), 1);
  s.upload(ground);
  glDrawArrays(GL_TRIANGLES, 0, 6);
  glUniform1i(glGetUniformLocation(s.program, "is_floor"), 0);
  for (const ColouredMesh& mesh : meshes) {
    if (mesh.positions.empty()) continue;
    s.upload(mesh);
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(mesh.positions.size()));
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, s.multisampled);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, s.resolved);
  glBlitFramebuffer(0, 0, s.width, s.height, 0, 0, s.width, s.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, s.resolved);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  s.rows.resize(static_cast<std::size_t>(s.width) * s.height * 3);
  glReadPixels(0, 0, s.width, s.height, GL_RGB, GL_UNSIGNED_BYTE, s.rows.data());
  if (glGetError() != GL_NO_ERROR) return general_error("OpenGL failed drawing a frame");
  out.width = s.width;
  out.height = s.height;
  out.pixels.resize(s.rows.size());
  const std::size_t row = static_cast<std::size_t>(s.width) * 3;
  for (int y = 0; y < s.height; ++y)  // OpenGL's rows run bottom to top
    std::memcpy(&out.pixels[static_cast<std::size_t>(y) * row], &s.rows[static_cast<std::size_t>(s.height - 1 - y) * row], row);
  return {};
}

}  // namespace video
}  // namespace bvhtok
