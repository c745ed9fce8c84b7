#include "runtime/depth_source.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "render/depth_png.h"

namespace transteleop {
namespace {

// Pixels around the projected meshes that a synthetic frame's window keeps: the crop needs 1
// (hand_crop.h), the noise model's edge and normal estimates look 1 pixel further.
constexpr int kWindowMarginPx = 3;

// SplitMix64's finaliser: decorrelates the noise seeds of neighbouring frame ids.
uint64_t mix_seed(uint64_t seed, uint64_t frame_id) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (frame_id + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Grows *box (u0, v0, u1, v1 in pixels) by the projections of the mesh's vertices; false when a
// vertex is not in front of the camera (its projection means nothing: render the whole frame).
bool grow_by_projection(const Camera& camera, const TriangleMesh& mesh, double min_depth_m,
                        Eigen::Vector4f* box) {
  const Eigen::Isometry3f T_camera_world = camera.T_world_camera.inverse().cast<float>();
  const CameraIntrinsics& k = camera.intrinsics;
  for (const Eigen::Vector3f& v_world : mesh.vertices) {
    const Eigen::Vector3f p = T_camera_world * v_world;
    if (!(p.z() > float(min_depth_m))) return false;
    const float u = float(k.fx_px) * p.x() / p.z() + float(k.cx_px);
    const float v = float(k.fy_px) * p.y() / p.z() + float(k.cy_px);
    (*box)[0] = std::min((*box)[0], u);
    (*box)[1] = std::min((*box)[1], v);
    (*box)[2] = std::max((*box)[2], u);
    (*box)[3] = std::max((*box)[3], v);
  }
  return true;
}

// The window of the sensor frame holding every projected vertex plus the margin (the renderer
// draws a window exactly as the full frame there, depth_renderer.h); empty when nothing is in it.
cv::Rect render_window(const Camera& camera, const std::vector<MeshInstance>& meshes) {
  const cv::Rect frame(0, 0, camera.intrinsics.width_px, camera.intrinsics.height_px);
  const double min_depth_m = DepthRendererOptions{}.min_depth_m;
  Eigen::Vector4f box(INFINITY, INFINITY, -INFINITY, -INFINITY);
  for (const MeshInstance& m : meshes)
    if (!grow_by_projection(camera, *m.mesh, min_depth_m, &box)) return frame;
  if (!(box[0] <= box[2])) return {};
  // Frame-sized bounds first, so a hand far outside the image cannot overflow an int.
  const float limit = float(std::max(frame.width, frame.height) + 2 * kWindowMarginPx);
  auto clampf = [&](float x) { return std::clamp(x, -limit, 2 * limit); };
  const int x0 = int(std::floor(clampf(box[0]))) - kWindowMarginPx;
  const int y0 = int(std::floor(clampf(box[1]))) - kWindowMarginPx;
  const int x1 = int(std::ceil(clampf(box[2]))) + kWindowMarginPx;
  const int y1 = int(std::ceil(clampf(box[3]))) + kWindowMarginPx;
  return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1) & frame;
}

bool is_png(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".png";
}

}  // namespace

// ---- PlaybackClock ----

int64_t PlaybackClock::index_at(double now_s) {
  if (!started) {
    start_s = now_s;
    started = true;
  }
  // The small slack keeps a tick computed as start + k / rate from landing on frame k - 1.
  const double k = std::floor((now_s - start_s) * rate_hz + 1e-6);
  return k < 0.0 ? 0 : int64_t(k);
}

// ---- PngDirectorySource ----

PngDirectorySource::PngDirectorySource(const PngDirectoryOptions& options) : options_(options) {
  namespace fs = std::filesystem;
  if (!std::isfinite(options_.rate_hz) || options_.rate_hz <= 0.0)
    throw Error(str("PNG depth source '", options_.directory, "': rate_hz = ", options_.rate_hz,
                    ", expected a positive number"));
  std::error_code ec;
  if (!fs::is_directory(options_.directory, ec))
    throw Error(str("PNG depth source '", options_.directory, "': not a directory"));
  for (const fs::directory_entry& e : fs::directory_iterator(options_.directory))
    if (e.is_regular_file() && is_png(e.path())) files_.push_back(e.path().string());
  if (files_.empty())
    throw Error(str("PNG depth source '", options_.directory,
                    "': no .png files (expected 16-bit depth frames in mm)"));
  std::sort(files_.begin(), files_.end());
  size_ = read_depth_png_u16(files_.front()).size();
  play_.rate_hz = options_.rate_hz;
}

bool PngDirectorySource::latest(double now_s, DepthFrame* frame) {
  const int64_t n = int64_t(files_.size());
  int64_t k = play_.index_at(now_s);
  if (!options_.loop && k >= n) {
    finished_ = true;
    k = n - 1;
  }
  if (k != current_.frame_id && k != failed_id_) {
    const std::string& path = files_[size_t(k % n)];
    try {
      current_.depth_mm = read_depth_png_u16(path);
    } catch (const Error& e) {
      failed_id_ = k;  // not read again; the last good frame stays the newest
      throw Error(str("PNG depth source frame ", k, ": ", e.what()));
    }
    current_.frame_id = k;
    current_.capture_time_s = play_.capture_time_s(k);
  }
  if (current_.frame_id < 0) return false;
  *frame = current_;
  return true;
}

std::string PngDirectorySource::description() const {
  return str("PNG directory ", options_.directory, " (", files_.size(), " frames of ", size_.width,
             "x", size_.height, " at ", options_.rate_hz, " Hz", options_.loop ? ", looped" : "",
             ")");
}

// ---- SyntheticHandSource ----

void validate_synthetic_source(const SyntheticSourceOptions& o) {
  if (!std::isfinite(o.rate_hz) || o.rate_hz <= 0.0)
    throw Error(
        str("synthetic depth source: rate_hz = ", o.rate_hz, ", expected a positive number"));
  validate_hand_motion(o.motion);
  validate_mount(o.mount);
  if (o.forearm) validate_forearm_shape(o.forearm_shape, "synthetic depth source forearm");
  if (o.sensor_noise) validate_sensor_noise(o.noise);
}

SyntheticHandSource::SyntheticHandSource(const SyntheticSourceOptions& options)
    : options_(options), motion_(options.motion) {
  validate_synthetic_source(options_);
  const std::string path =
      options_.mesh_path.empty() ? default_human_hand_path(options_.side) : options_.mesh_path;
  model_ = std::make_unique<HumanHandModel>(HumanHandModel::load(path, options_.side));
  renderer_ = std::make_unique<DepthRenderer>();
  // The camera hangs on the forearm frame, which is the human world (the wrist pose is the
  // identity in the motion), as the dataset renders it.
  camera_ = forearm_human_camera(Eigen::Isometry3d::Identity(), options_.mount);
  if (options_.forearm)
    make_forearm_mesh(options_.forearm_shape, options_.motion.scale, &forearm_mesh_);
  play_.rate_hz = options_.rate_hz;
}

SyntheticHandSource::~SyntheticHandSource() = default;

cv::Mat SyntheticHandSource::render_at(double t_s, uint64_t noise_seed) {
  // 1. Pose the hand on the motion.
  pose_human_hand(*model_, motion_.pose_at(t_s), &posed_);
  std::vector<MeshInstance> meshes = {MeshInstance{&posed_.mesh, Eigen::Isometry3f::Identity()}};
  if (options_.forearm)
    meshes.push_back(MeshInstance{&forearm_mesh_, Eigen::Isometry3f::Identity()});
  // 2. Render the window that holds it, add the sensor's noise there.
  cv::Mat_<uint16_t> frame(camera_.intrinsics.height_px, camera_.intrinsics.width_px, uint16_t(0));
  const cv::Rect window = render_window(camera_, meshes);
  if (window.empty()) return frame;  // the hand is entirely outside the image
  renderer_->render_mm(camera_, meshes, window, &window_mm_);
  if (options_.sensor_noise)
    apply_sensor_noise(options_.noise, camera_.intrinsics, window.tl(), noise_seed, &window_mm_);
  // 3. Whole millimetres, as the camera gives them, in the full frame.
  depth_mm_to_u16(window_mm_).copyTo(frame(window));
  return frame;
}

bool SyntheticHandSource::latest(double now_s, DepthFrame* frame) {
  const int64_t k = play_.index_at(now_s);
  if (k != current_.frame_id) {
    const double t_s = double(k) / options_.rate_hz;
    current_.depth_mm = render_at(t_s, mix_seed(options_.motion.seed, uint64_t(k)));
    current_.frame_id = k;
    current_.capture_time_s = play_.capture_time_s(k);
  }
  *frame = current_;
  return true;
}

cv::Size SyntheticHandSource::frame_size() const {
  return {camera_.intrinsics.width_px, camera_.intrinsics.height_px};
}

std::string SyntheticHandSource::description() const {
  return str("synthetic ", hand_side_name(options_.side), " hand (open/close every ",
             options_.motion.period_s, " s, seed ", options_.motion.seed, ", ", options_.rate_hz,
             " Hz", options_.forearm ? ", forearm" : "",
             options_.sensor_noise ? ", sensor noise" : "", ")");
}

// ---- PushedFrameSource ----

PushedFrameSource::PushedFrameSource(cv::Size frame_size, std::string description)
    : size_(frame_size), description_(std::move(description)) {}

void PushedFrameSource::push(DepthFrame frame) {
  std::lock_guard<std::mutex> lock(mutex_);
  frame.frame_id = next_id_++;
  newest_ = std::move(frame);
}

void PushedFrameSource::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  finished_ = true;
}

bool PushedFrameSource::latest(double, DepthFrame* frame) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (newest_.frame_id < 0) return false;
  *frame = newest_;
  return true;
}

bool PushedFrameSource::finished() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return finished_;
}

}  // namespace transteleop
