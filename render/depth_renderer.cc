#include "render/depth_renderer.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <mutex>

#include "render/error.h"

namespace transteleop {
namespace {

// llvmpipe reads LP_NUM_THREADS when OSMesa creates its one process-wide screen (at the first
// context). This mirrors that once-per-process setting; it never overrides the user's variable.
void configure_llvmpipe_threads_once(int threads) {
  static std::once_flag once;
  std::call_once(once, [threads] {
    if (threads >= 0) setenv("LP_NUM_THREADS", std::to_string(threads).c_str(), /*overwrite=*/0);
  });
}

}  // namespace

struct DepthRenderer::Impl {
  DepthRendererOptions options;
  OSMesaContext context = nullptr;
  // OSMesa's "user buffer": it copies its colour buffer here only on glFlush/glFinish, which the
  // renderer never calls (it reads with glReadPixels), but the buffer must exist and be large
  // enough. (fb_height, fb_width) RGBA float. The framebuffer is always the whole sensor frame;
  // windows are drawn through the scissor (see render_mm).
  std::vector<float> host_buffer;
  int fb_width = 0, fb_height = 0;
  std::string version, renderer;
  // Scratch, reused across frames: camera-frame vertices (V, 3) metres, read-back (h, w) metres.
  std::vector<float> vertices_camera_m;
  std::vector<float> readback_m;

  // Binds the context to a (height, width) framebuffer; OSMesa reallocates its GL buffers only
  // when the size changes.
  void make_current(int width, int height) {
    if (width != fb_width || height != fb_height) {
      fb_width = width;
      fb_height = height;
      host_buffer.assign(static_cast<size_t>(fb_width) * fb_height * 4, 0.0f);
    }
    if (!OSMesaMakeCurrent(context, host_buffer.data(), GL_FLOAT, fb_width, fb_height))
      throw Error(str("DepthRenderer: OSMesaMakeCurrent failed for a ", fb_width, "x", fb_height,
                      " float RGBA buffer"));
  }
};

DepthRenderer::DepthRenderer(const DepthRendererOptions& options) : impl_(std::make_unique<Impl>()) {
  if (!(options.min_depth_m > 0.0) || !std::isfinite(options.min_depth_m))
    throw Error(str("DepthRendererOptions: min_depth_m must be a finite value > 0 m, found ",
                    options.min_depth_m));
  impl_->options = options;
  configure_llvmpipe_threads_once(options.llvmpipe_threads);
  // 24-bit depth (OSMesa's gallium frontend maps any depthBits >= 24 to Z24X8), no stencil/accum.
  impl_->context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (!impl_->context)
    throw Error("DepthRenderer: OSMesaCreateContextExt(OSMESA_RGBA, depth 24) failed; is Mesa's "
                "libosmesa6 (gallium llvmpipe) installed?");
  impl_->make_current(64, 64);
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
  glDisable(GL_CULL_FACE);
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
  xyz.resize(3 * total_vertices);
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
  impl_->make_current(W, H);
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

  // The same camera-frame array is the position and the colour: colour (R, G, B) = (X, Y, Z).
  GLint base = 0;
  for (const MeshInstance& instance : meshes) {
    if (instance.mesh->empty()) continue;
    static_assert(sizeof(Eigen::Vector3i) == 3 * sizeof(GLuint));
    // Indices are relative to this instance's first vertex in the shared array.
    glVertexPointer(3, GL_FLOAT, 0, xyz.data() + 3 * static_cast<size_t>(base));
    glColorPointer(3, GL_FLOAT, 0, xyz.data() + 3 * static_cast<size_t>(base));
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(3 * instance.mesh->triangles.size()),
                   GL_UNSIGNED_INT, instance.mesh->triangles.data());
    base += static_cast<GLint>(instance.mesh->vertices.size());
  }

  // Read the blue channel (camera z, metres), bottom-up, into (h, w); flip and scale to mm.
  impl_->readback_m.resize(static_cast<size_t>(w) * h);
  glReadPixels(roi_px.x, H - roi_px.y - h, w, h, GL_BLUE, GL_FLOAT, impl_->readback_m.data());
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
