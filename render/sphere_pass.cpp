// SPDX-License-Identifier: MIT
// OSMesa (Mesa llvmpipe) OpenGL 4.5 core context and the sphere-impostor pass: one instanced quad
// per sphere, ray-cast in the fragment shader with exact depth, written to a float framebuffer.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cstring>
#include <string>

#include <Eigen/LU>

#include "core/errors.h"
#include "render/detail/sphere_pass.h"

namespace cratersim::render::detail {

namespace {

constexpr const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec4 sphere;     // world centre xyz, radius
layout(location = 1) in float material;
uniform mat4 view;
uniform mat4 proj;
uniform bool ortho;
out vec3 v_center;
out float v_radius;
out vec3 v_pos;
flat out float v_material;
void main() {
    vec2 corner = vec2((gl_VertexID & 1) == 0 ? -1.0 : 1.0, (gl_VertexID & 2) == 0 ? -1.0 : 1.0);
    vec3 c = (view * vec4(sphere.xyz, 1.0)).xyz;
    float r = sphere.w;
    vec3 p;
    if (ortho) {
        p = c + vec3(corner * r * 1.02, r);  // in front of the sphere, covering its disc
    } else {
        // A quad facing the camera at the sphere's front, as large as the silhouette cone there.
        float d = length(c);
        vec3 to_cam = -c / d;
        vec3 up = abs(to_cam.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
        vec3 ax = normalize(cross(up, to_cam));
        vec3 ay = cross(to_cam, ax);
        float front = max(d - r, 1e-6);
        float half_size = 1.05 * front * r / sqrt(max(d * d - r * r, 1e-12));
        p = c + to_cam * r + (corner.x * ax + corner.y * ay) * half_size;
    }
    v_center = c;
    v_radius = r;
    v_pos = p;
    v_material = material;
    gl_Position = proj * vec4(p, 1.0);
}
)";

constexpr const char* kFragmentShader = R"(#version 450 core
in vec3 v_center;
in float v_radius;
in vec3 v_pos;
flat in float v_material;
uniform mat4 proj;
uniform mat4 inv_view;
uniform bool ortho;
uniform vec3 light_dir;
layout(location = 0) out vec4 out_surface;  // elevation, Lambert factor, material, 1
layout(location = 1) out float out_depth;   // view distance
void main() {
    vec3 ro = ortho ? vec3(v_pos.xy, 0.0) : vec3(0.0);
    vec3 rd = ortho ? vec3(0.0, 0.0, -1.0) : normalize(v_pos);
    vec3 oc = ro - v_center;
    float b = dot(oc, rd);
    float c = dot(oc, oc) - v_radius * v_radius;
    float h = b * b - c;
    if (h < 0.0) discard;
    float t = -b - sqrt(h);
    vec3 p = ro + t * rd;
    vec3 n = (p - v_center) / v_radius;
    vec4 clip = proj * vec4(p, 1.0);
    gl_FragDepth = 0.5 * clip.z / clip.w + 0.5;
    float elevation = -(inv_view * vec4(p, 1.0)).y;
    float shade = max(dot(n, light_dir), 0.0);  // Lambert; views.cpp mixes in the ambient part
    out_surface = vec4(elevation, shade, v_material, 1.0);
    out_depth = -p.z;
}
)";

std::string shader_log(GLuint obj, bool program)
{
    GLint len = 0;
    if (program) glGetProgramiv(obj, GL_INFO_LOG_LENGTH, &len);
    else glGetShaderiv(obj, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
    if (program) glGetProgramInfoLog(obj, len, nullptr, log.data());
    else glGetShaderInfoLog(obj, len, nullptr, log.data());
    return log;
}

GLuint compile(GLenum type, std::initializer_list<const char*> sources)
{
    const GLuint s = glCreateShader(type);
    std::vector<const char*> src(sources);
    glShaderSource(s, static_cast<GLsizei>(src.size()), src.data(), nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) throw RenderError("OpenGL shader does not compile: " + shader_log(s, false));
    return s;
}

// Owns an OSMesa context, made current on a tiny dummy buffer: all drawing goes to an FBO.
class Context {
public:
    Context()
    {
        const int attribs[] = {OSMESA_FORMAT,
                               OSMESA_RGBA,
                               OSMESA_DEPTH_BITS,
                               24,
                               OSMESA_PROFILE,
                               OSMESA_CORE_PROFILE,
                               OSMESA_CONTEXT_MAJOR_VERSION,
                               4,
                               OSMESA_CONTEXT_MINOR_VERSION,
                               5,
                               0};
        ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
        if (!ctx_)
            throw RenderError(
                "no OpenGL context: OSMesa could not create an OpenGL 4.5 core context (Mesa's llvmpipe "
                "is needed; check the libosmesa6 package and that MESA_GL_VERSION_OVERRIDE is not "
                "set below 4.5)");
        if (!OSMesaMakeCurrent(ctx_, dummy_, GL_UNSIGNED_BYTE, 1, 1)) {
            OSMesaDestroyContext(ctx_);
            throw RenderError("no OpenGL context: OSMesaMakeCurrent failed");
        }
    }
    ~Context() { OSMesaDestroyContext(ctx_); }
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

private:
    OSMesaContext ctx_ = nullptr;
    unsigned char dummy_[4] = {0, 0, 0, 0};
};

void check_gl(const char* what)
{
    const GLenum e = glGetError();
    if (e != GL_NO_ERROR)
        throw RenderError(std::string("OpenGL error during ") + what + " (code " + std::to_string(e) + ")");
}

}  // namespace

int max_image_size()
{
    return 16384;  // OSMESA_MAX_WIDTH/HEIGHT and GL_MAX_RENDERBUFFER_SIZE of Mesa 22's llvmpipe
}

SurfaceBuffer render_spheres(const SphereBatch& batch, const Camera& camera, int width, int height,
                             const Eigen::Vector3f& light_dir_view)
{
    if (width <= 0 || height <= 0 || width > max_image_size() || height > max_image_size())
        throw RenderError("unsupported image size " + std::to_string(width) + "x" + std::to_string(height) +
                          ": allowed 1 to " + std::to_string(max_image_size()) + " pixels a side");
    Context context;

    GLint max_rb = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
    if (width > max_rb || height > max_rb)
        throw RenderError("unsupported image size " + std::to_string(width) + "x" + std::to_string(height) +
                          ": this OpenGL allows at most " + std::to_string(max_rb) + " pixels a side");

    GLuint fbo = 0, rb[3] = {0, 0, 0};
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glGenRenderbuffers(3, rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[0]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[0]);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[1]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_R32F, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, rb[1]);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[2]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb[2]);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw RenderError("OpenGL float framebuffer of " + std::to_string(width) + "x" + std::to_string(height) +
                          " is not supported here");
    const GLenum draw_buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(2, draw_buffers);

    const GLuint vs = compile(GL_VERTEX_SHADER, {kVertexShader});
    const GLuint fs = compile(GL_FRAGMENT_SHADER, {kFragmentShader});
    const GLuint prog = glCreateProgram();
    glAttachShader(prog, vs);
    glAttachShader(prog, fs);
    glLinkProgram(prog);
    GLint linked = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &linked);
    if (!linked) throw RenderError("OpenGL program does not link: " + shader_log(prog, true));
    glUseProgram(prog);

    const Eigen::Matrix4f inv_view = camera.view.inverse();
    glUniformMatrix4fv(glGetUniformLocation(prog, "view"), 1, GL_FALSE, camera.view.data());
    glUniformMatrix4fv(glGetUniformLocation(prog, "proj"), 1, GL_FALSE, camera.proj.data());
    glUniformMatrix4fv(glGetUniformLocation(prog, "inv_view"), 1, GL_FALSE, inv_view.data());
    glUniform1i(glGetUniformLocation(prog, "ortho"), camera.orthographic ? 1 : 0);
    const Eigen::Vector3f l = light_dir_view.normalized();
    glUniform3f(glGetUniformLocation(prog, "light_dir"), l.x(), l.y(), l.z());

    GLuint vao = 0, vbo[2] = {0, 0};
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(2, vbo);
    std::vector<float> material(batch.material.begin(), batch.material.end());
    glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(batch.xyzr.size() * sizeof(float)), batch.xyzr.data(),
                 GL_STATIC_DRAW);
    glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, 0, nullptr);
    glEnableVertexAttribArray(0);
    glVertexAttribDivisor(0, 1);
    glBindBuffer(GL_ARRAY_BUFFER, vbo[1]);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(material.size() * sizeof(float)), material.data(),
                 GL_STATIC_DRAW);
    glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribDivisor(1, 1);

    glViewport(0, 0, width, height);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    const float clear_surface[4] = {0.f, 0.f, 0.f, 0.f};
    const float clear_depth_value[1] = {0.f};
    glClearBufferfv(GL_COLOR, 0, clear_surface);
    glClearBufferfv(GL_COLOR, 1, clear_depth_value);
    glClear(GL_DEPTH_BUFFER_BIT);
    if (batch.size() > 0) glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(batch.size()));
    check_gl("drawing spheres");

    const std::size_t n = static_cast<std::size_t>(width) * height;
    std::vector<float> surface(n * 4), depth(n);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_FLOAT, surface.data());
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, width, height, GL_RED, GL_FLOAT, depth.data());
    check_gl("reading pixels back");

    glDeleteBuffers(2, vbo);
    glDeleteVertexArrays(1, &vao);
    glDeleteProgram(prog);
    glDeleteShader(vs);
    glDeleteShader(fs);
    glDeleteRenderbuffers(3, rb);
    glDeleteFramebuffers(1, &fbo);

    SurfaceBuffer out;
    out.width = width;
    out.height = height;
    out.elevation_m.resize(n);
    out.shade.resize(n);
    out.depth_m.resize(n);
    out.material.resize(n);
    out.hit.resize(n);
    for (int y = 0; y < height; ++y) {
        const std::size_t src_row = static_cast<std::size_t>(height - 1 - y) * width;  // GL rows go up
        const std::size_t dst_row = static_cast<std::size_t>(y) * width;
        for (int x = 0; x < width; ++x) {
            const float* s = &surface[(src_row + x) * 4];
            const std::size_t d = dst_row + x;
            out.elevation_m[d] = s[0];
            out.shade[d] = s[1];
            out.material[d] = static_cast<std::uint8_t>(s[2] + 0.5f);
            out.hit[d] = s[3] > 0.5f ? 1 : 0;
            out.depth_m[d] = depth[src_row + x];
        }
    }
    return out;
}

}  // namespace cratersim::render::detail
