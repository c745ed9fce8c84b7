#include "render/depth_renderer.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <malloc.h>
#include <limits>
#include <mutex>

#include "core/error.h"

namespace transteleop {
namespace {

// Process-wide settings, applied once, by the first renderer (see DepthRendererOptions):
// llvmpipe reads LP_NUM_THREADS when OSMesa creates its one process-wide screen (at the first
// context); never overrides the user's variable. The malloc settings stop glibc from returning
// llvmpipe's per-frame scratch (binning blocks, vertex buffers) to the kernel after every frame
// and faulting it back in on the next (measured: ~40% of a small frame's time went to page faults).
void configure_process_once(const DepthRendererOptions& options) {
  static std::once_flag once;
  std::call_once(once, [&options] {
    if (options.llvmpipe_threads >= 0)
      setenv("LP_NUM_THREADS", std::to_string(options.llvmpipe_threads).c_str(), /*overwrite=*/0);
    if (options.keep_freed_memory) {
      mallopt(M_TRIM_THRESHOLD, 256 << 20);
      mallopt(M_MMAP_THRESHOLD, 64 << 20);
    }
  });
}

}  // namespace

struct DepthRenderer::Impl {
  DepthRendererOptions options;
  OSMesaContext context = nullptr;
  // OSMesa's own window-system buffer is a 1x1 dummy: OSMesa copies its colour buffer into it
  // only on glFlush/glFinish, which the renderer never calls. Drawing goes to a framebuffer
  // object of the sensor's size: a 32-bit float red colour renderbuffer (the camera z, metres)
  // and a 32-bit float depth renderbuffer (visibility only), 8 bytes a pixel instead of the 20 of
  // OSMesa's RGBA float buffer plus depth, and read back in its native format.
  float dummy_buffer[4] = {0, 0, 0, 0};
  GLuint framebuffer = 0, colour_buffer = 0, depth_buffer = 0;
  int fb_width = 0, fb_height = 0;
  std::string version, renderer;
  // Scratch, reused across frames: camera-frame vertices (V, 3) metres plus 2 floats of padding,
  // read-back (h, w) metres, drawn triangles (3 T).
  std::vector<float> vertices_camera_m;
  std::vector<float> readback_m;
  std::vector<GLuint> indices;

  void make_current() {
    if (!OSMesaMakeCurrent(context, dummy_buffer, GL_FLOAT, 1, 1))
      throw Error("DepthRenderer: OSMesaMakeCurrent failed for its 1x1 float RGBA buffer");
  }

  // (Re)allocates the framebuffer object for a (height, width) sensor; the context is current.
  void ensure_framebuffer(int width, int height) {
    if (framebuffer != 0 && width == fb_width && height == fb_height) return;
    if (framebuffer == 0) {
      glGenFramebuffers(1, &framebuffer);
      glGenRenderbuffers(1, &colour_buffer);
      glGenRenderbuffers(1, &depth_buffer);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
    glBindRenderbuffer(GL_RENDERBUFFER, colour_buffer);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_R32F, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_buffer);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_buffer);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_buffer);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw Error(str("DepthRenderer: a ", width, "x", height, " R32F + DEPTH32F framebuffer is not "
                      "complete (status 0x", std::hex, status, ") with '", version, "'"));
    fb_width = width;
    fb_height = height;
  }
};

DepthRenderer::DepthRenderer(const DepthRendererOptions& options) : impl_(std::make_unique<Impl>()) {
  if (!(options.min_depth_m > 0.0) || !std::isfinite(options.min_depth_m))
    throw Error(str("DepthRendererOptions: min_depth_m must be a finite value > 0 m, found ",
                    options.min_depth_m));
  impl_->options = options;
  configure_process_once(options);
  // No depth, stencil or accumulation buffer of OSMesa's own: the framebuffer object has them.
  impl_->context = OSMesaCreateContextExt(OSMESA_RGBA, 0, 0, 0, nullptr);
  if (!impl_->context)
    throw Error("DepthRenderer: OSMesaCreateContextExt(OSMESA_RGBA) failed; is Mesa's "
                "libosmesa6 (gallium llvmpipe) installed?");
  impl_->make_current();
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  impl_->version = version ? version : "";
  impl_->renderer = renderer ? renderer : "";
  int major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major < 3) {
    OSMesaDestroyContext(impl_->context);
    impl_->context = nullptr;
    throw Error(str("DepthRenderer: needs OpenGL >= 3.0 (compatibility profile) for unclamped float "
                    "vertex colours, OSMesa offers '", impl_->version, "'"));
  }
  // Fixed state for the context's whole life: no lighting, culling, blending or dithering; the
  // vertex colour (the camera-frame position) goes to the float colour buffer unclamped.
  glClampColor(GL_CLAMP_VERTEX_COLOR, GL_FALSE);
  glClampColor(GL_CLAMP_FRAGMENT_COLOR, GL_FALSE);
  glClampColor(GL_CLAMP_READ_COLOR, GL_FALSE);
  glDisable(GL_LIGHTING);
  if (options.cull_back_faces) {
    // The projection keeps the on-screen orientation (y is flipped twice: by the OpenCV frame's
    // y-down axis and by GL's bottom-up rows), so counter-clockwise from outside is GL_CCW.
    glEnable(GL_CULL_FACE);
    glFrontFace(GL_CCW);
    glCullFace(GL_BACK);
  } else {
    glDisable(GL_CULL_FACE);
  }
  glDisable(GL_BLEND);
  glDisable(GL_DITHER);
  glShadeModel(GL_SMOOTH);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_SCISSOR_TEST);
  glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  glClearDepth(1.0);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) {
    OSMesaDestroyContext(impl_->context);
    impl_->context = nullptr;
    throw Error(str("DepthRenderer: GL error 0x", std::hex, error, " while setting up '",
                    impl_->version, "'"));
  }
}

DepthRenderer::~DepthRenderer() {
  // Destroying the context frees its framebuffer objects with it.
  if (impl_ && impl_->context) OSMesaDestroyContext(impl_->context);
}

DepthRenderer::DepthRenderer(DepthRenderer&&) noexcept = default;
DepthRenderer& DepthRenderer::operator=(DepthRenderer&& other) noexcept {
  if (this != &other) {
    if (impl_ && impl_->context) OSMesaDestroyContext(impl_->context);
    impl_ = std::move(other.impl_);
  }
  return *this;
}

const std::string& DepthRenderer::gl_version() const { return impl_->version; }
const std::string& DepthRenderer::gl_renderer() const { return impl_->renderer; }

cv::Mat1f DepthRenderer::render_mm(const Camera& camera, const std::vector<MeshInstance>& meshes) {
  validate_camera(camera, "DepthRenderer camera");
  cv::Mat1f depth_mm;
  render_mm(camera, meshes, cv::Rect(0, 0, camera.intrinsics.width_px, camera.intrinsics.height_px),
            &depth_mm);
  return depth_mm;
}

void DepthRenderer::render_mm(const Camera& camera, const std::vector<MeshInstance>& meshes,
                              const cv::Rect& roi_px, cv::Mat1f* depth_mm) {
  TT_CHECK(depth_mm != nullptr);
  TT_CHECK(impl_ && impl_->context, "use of a moved-from DepthRenderer");
  validate_camera(camera, "DepthRenderer camera");
  const CameraIntrinsics& k = camera.intrinsics;
  const cv::Rect frame(0, 0, k.width_px, k.height_px);
  if (roi_px.width <= 0 || roi_px.height <= 0 || (roi_px & frame) != roi_px)
    throw Error(str("DepthRenderer: window ", roi_px.width, "x", roi_px.height, " at (", roi_px.x,
                    ", ", roi_px.y, ") must be non-empty and inside the ", k.width_px, "x",
                    k.height_px, " sensor frame"));
  for (size_t i = 0; i < meshes.size(); ++i) {
    const TriangleMesh* mesh = meshes[i].mesh;
    if (!mesh) throw Error(str("DepthRenderer: mesh instance ", i, " has a null mesh pointer"));
    const int n = static_cast<int>(mesh->vertices.size());
    for (size_t t = 0; t < mesh->triangles.size(); ++t) {
      const Eigen::Vector3i& tri = mesh->triangles[t];
      if (tri.minCoeff() < 0 || tri.maxCoeff() >= n)
        throw Error(str("DepthRenderer: mesh instance ", i, " triangle ", t, " indexes (",
                        tri.transpose(), ") outside its ", n, " vertices"));
    }
  }

  const int w = roi_px.width, h = roi_px.height;
  depth_mm->create(h, w);
  depth_mm->setTo(0.0f);

  // Camera-frame vertices of every instance, and the scene's depth range for near/far.
  const Eigen::Isometry3d T_camera_world = camera.T_world_camera.inverse();
  std::vector<float>& xyz = impl_->vertices_camera_m;
  size_t total_vertices = 0;
  for (const MeshInstance& instance : meshes)
    if (!instance.mesh->empty()) total_vertices += instance.mesh->vertices.size();
  xyz.resize(3 * total_vertices + 2);  // +2: the colour array starts 2 floats in (see below)
  double z_min = std::numeric_limits<double>::infinity(), z_max = -z_min;
  size_t offset = 0;
  for (size_t i = 0; i < meshes.size(); ++i) {
    const MeshInstance& instance = meshes[i];
    if (instance.mesh->empty()) continue;
    const Eigen::Isometry3f T_camera_mesh =
        (T_camera_world * instance.T_world_mesh.cast<double>()).cast<float>();
    for (const Eigen::Vector3f& v : instance.mesh->vertices) {
      const Eigen::Vector3f p = T_camera_mesh * v;
      if (!p.allFinite())
        throw Error(str("DepthRenderer: mesh instance ", i, " has a non-finite vertex (",
                        v.transpose(), ") or pose"));
      xyz[offset++] = p.x();
      xyz[offset++] = p.y();
      xyz[offset++] = p.z();
      z_min = std::min<double>(z_min, p.z());
      z_max = std::max<double>(z_max, p.z());
    }
  }
  const double near_m = std::max(impl_->options.min_depth_m, 0.99 * z_min);
  if (total_vertices == 0 || z_max <= near_m) return;  // nothing in front of the camera
  const double far_m = 1.01 * z_max;

  // The framebuffer and viewport are always the whole sensor frame and the window is cut out by
  // the scissor: the rasterizer then computes every pixel of the window exactly as in a full
  // render (same projection, same window coordinates, same fixed-point edge functions and
  // attribute planes), so windows are bit-identical to the full frame, while llvmpipe bins,
  // shades and reads back only the 64x64 tiles the window touches.
  const int W = k.width_px, H = k.height_px;
  impl_->make_current();
  impl_->ensure_framebuffer(W, H);
  glViewport(0, 0, W, H);
  glScissor(roi_px.x, H - roi_px.y - h, w, h);  // GL rows count from the bottom
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  // Projection from the OpenCV camera frame to GL clip space. GL samples window pixel j at
  // j + 0.5 and its rows run bottom-up, so x_gl = u + 0.5 and y_gl = H - (v + 0.5), with
  // (u, v) = (fx X/Z + cx, fy Y/Z + cy). With w_clip = Z:
  //   x_clip = (2 fx / W) X + (2 (cx + 0.5) / W - 1) Z
  //   y_clip = -(2 fy / H) Y + (1 - 2 (cy + 0.5) / H) Z
  //   z_clip = A Z + B, A = (f + n) / (f - n), B = -2 f n / (f - n)  (z_ndc = -1 at n, +1 at f)
  const double a = (far_m + near_m) / (far_m - near_m);
  const double b = -2.0 * far_m * near_m / (far_m - near_m);
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * k.fx_px / W;
  P(0, 2) = 2.0 * (k.cx_px + 0.5) / W - 1.0;
  P(1, 1) = -2.0 * k.fy_px / H;
  P(1, 2) = 1.0 - 2.0 * (k.cy_px + 0.5) / H;
  P(2, 2) = a;
  P(2, 3) = b;
  P(3, 2) = 1.0;
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixd(P.data());  // Eigen is column-major, as GL expects
  glMatrixMode(GL_MODELVIEW);

  // One draw for the whole scene: indices offset to each instance's first vertex in the shared
  // array. Triangles whose three vertices lie in front of the near plane and whose projected
  // bounds (plus a 1 px guard for rounding) miss the window are skipped: they cannot cover a pixel
  // centre of the window, so the window's pixels are unchanged, and llvmpipe's per-triangle cost
  // (the bulk of a frame) is only paid for triangles that can matter.
  std::vector<GLuint>& indices = impl_->indices;
  indices.clear();
  const float u_lo = static_cast<float>(roi_px.x) - 1.5f, u_hi = static_cast<float>(roi_px.x + w) + 0.5f;
  const float v_lo = static_cast<float>(roi_px.y) - 1.5f, v_hi = static_cast<float>(roi_px.y + h) + 0.5f;
  const float fx = static_cast<float>(k.fx_px), fy = static_cast<float>(k.fy_px);
  const float cx = static_cast<float>(k.cx_px), cy = static_cast<float>(k.cy_px);
  const float near_f = static_cast<float>(near_m);
  GLuint base = 0;
  for (const MeshInstance& instance : meshes) {
    if (instance.mesh->empty()) continue;
    for (const Eigen::Vector3i& tri : instance.mesh->triangles) {
      const float* p[3] = {&xyz[3 * (base + tri[0])], &xyz[3 * (base + tri[1])], &xyz[3 * (base + tri[2])]};
      if (p[0][2] > near_f && p[1][2] > near_f && p[2][2] > near_f) {
        float u_min = 1e30f, u_max = -1e30f, v_min = 1e30f, v_max = -1e30f;
        for (const float* q : p) {
          const float u = fx * q[0] / q[2] + cx, v = fy * q[1] / q[2] + cy;
          u_min = std::min(u_min, u);
          u_max = std::max(u_max, u);
          v_min = std::min(v_min, v);
          v_max = std::max(v_max, v);
        }
        if (u_max < u_lo || u_min > u_hi || v_max < v_lo || v_min > v_hi) continue;
      }
      indices.push_back(base + static_cast<GLuint>(tri[0]));
      indices.push_back(base + static_cast<GLuint>(tri[1]));
      indices.push_back(base + static_cast<GLuint>(tri[2]));
    }
    base += static_cast<GLuint>(instance.mesh->vertices.size());
  }
  if (!indices.empty()) {
    // Position of vertex i = (X, Y, Z)_i; colour of vertex i = (Z_i, X_i+1, Y_i+1): the colour
    // array starts at the first Z with the same stride, so red (the one channel stored) is Z.
    glVertexPointer(3, GL_FLOAT, 3 * sizeof(float), xyz.data());
    glColorPointer(3, GL_FLOAT, 3 * sizeof(float), xyz.data() + 2);
    glDrawRangeElements(GL_TRIANGLES, 0, base - 1, static_cast<GLsizei>(indices.size()),
                        GL_UNSIGNED_INT, indices.data());
  }

  // Read the red channel (camera z, metres), bottom-up, into (h, w); flip and scale to mm.
  impl_->readback_m.resize(static_cast<size_t>(w) * h);
  glReadPixels(roi_px.x, H - roi_px.y - h, w, h, GL_RED, GL_FLOAT, impl_->readback_m.data());
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR)
    throw Error(str("DepthRenderer: GL error 0x", std::hex, error, " while rendering a ", std::dec,
                    w, "x", h, " window"));
  for (int r = 0; r < h; ++r) {
    const float* src = impl_->readback_m.data() + static_cast<size_t>(h - 1 - r) * w;
    float* dst = depth_mm->ptr<float>(r);
    for (int c = 0; c < w; ++c) dst[c] = 1000.0f * src[c];
  }
}

cv::Mat_<uint16_t> depth_mm_to_u16(const cv::Mat1f& depth_mm) {
  cv::Mat_<uint16_t> out(depth_mm.size());
  for (int r = 0; r < depth_mm.rows; ++r) {
    const float* src = depth_mm.ptr<float>(r);
    uint16_t* dst = out.ptr<uint16_t>(r);
    for (int c = 0; c < depth_mm.cols; ++c) {
      const float d = src[c];
      dst[c] = (std::isfinite(d) && d > 0.0f)
                   ? static_cast<uint16_t>(std::min(65535.0f, std::nearbyint(d)))
                   : uint16_t{0};
    }
  }
  return out;
}

cv::Mat1f depth_u16_to_mm(const cv::Mat_<uint16_t>& depth_u16_mm) {
  cv::Mat1f out;
  depth_u16_mm.convertTo(out, CV_32F);
  return out;
}

}  // namespace transteleop
