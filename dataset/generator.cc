#include "dataset/generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.h"
#include "dataset/pose_sampler.h"
#include "dataset/retarget_seeds.h"
#include "render/sensor_noise.h"

namespace transteleop {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Pixels around the projected mesh that the human window keeps: the crop needs 1 (hand_crop.h),
// the noise model's edge and normal estimates look 1 pixel further.
constexpr int kWindowMarginPx = 3;
// Tags that split a candidate's seed into independent streams.
constexpr uint64_t kNoiseStream = 0x6E6F697365ull;  // "noise"

// The window of the sensor frame holding every projected vertex of `mesh` plus the margin, or the
// whole frame when a vertex is not in front of the camera (its projection is meaningless).
cv::Rect human_window(const Camera& camera, const TriangleMesh& mesh, double min_depth_m) {
  const cv::Rect frame(0, 0, camera.intrinsics.width_px, camera.intrinsics.height_px);
  const Eigen::Isometry3f T_camera_world = camera.T_world_camera.inverse().cast<float>();
  const float fx = float(camera.intrinsics.fx_px), fy = float(camera.intrinsics.fy_px);
  const float cx = float(camera.intrinsics.cx_px), cy = float(camera.intrinsics.cy_px);
  float u_min = INFINITY, u_max = -INFINITY, v_min = INFINITY, v_max = -INFINITY;
  for (const Eigen::Vector3f& v_world : mesh.vertices) {
    const Eigen::Vector3f p = T_camera_world * v_world;
    if (!(p.z() > float(min_depth_m))) return frame;
    const float u = fx * p.x() / p.z() + cx, v = fy * p.y() / p.z() + cy;
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  }
  if (mesh.vertices.empty()) return {};
  // Frame-sized bounds first, so a hand far outside the image cannot overflow an int.
  const float limit = float(std::max(frame.width, frame.height) + 2 * kWindowMarginPx);
  auto clampf = [&](float x) { return std::clamp(x, -limit, 2 * limit); };
  const int x0 = int(std::floor(clampf(u_min))) - kWindowMarginPx;
  const int y0 = int(std::floor(clampf(v_min))) - kWindowMarginPx;
  const int x1 = int(std::ceil(clampf(u_max))) + kWindowMarginPx;
  const int y1 = int(std::ceil(clampf(v_max))) + kWindowMarginPx;
  return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1) & frame;
}

}  // namespace

std::shared_ptr<const GeneratorModels> load_generator_models(const DatasetConfig& config) {
  auto models = std::make_shared<GeneratorModels>();
  models->config = config;
  models->robot = load_robot_pair_models(config.robot_model, config.package_paths,
                                         config.mapping_path, config.retarget, config.robot_crop,
                                         config.robot_render);
  const HandSide side = models->robot->mapping.human_side;
  const std::string mesh =
      config.human_mesh_path.empty() ? default_human_hand_path(side) : config.human_mesh_path;
  models->human = std::make_shared<const HumanHandModel>(HumanHandModel::load(mesh, side));
  validate_pose_sampler_config(config.pose_sampler);
  validate_hand_crop(config.human_crop);
  if (config.human_forearm) validate_forearm_shape(config.forearm, "human.forearm");
  if (config.sensor_noise_enabled) validate_sensor_noise(config.sensor_noise);
  // Warm-start seeds: the robot configurations of the sampler's prototypes.
  Retargeter retargeter(models->robot->robot, models->robot->mapping, config.retarget);
  models->robot->retarget_seeds = prototype_seed_configurations(&retargeter, *models->human);
  return models;
}

uint64_t candidate_seed(uint64_t config_seed, int64_t shard, int64_t index, int attempt) {
  const uint64_t first = derive_sample_seed(config_seed, uint64_t(shard), uint64_t(index));
  return attempt == 0 ? first : derive_sample_seed(first, uint64_t(attempt), 0);
}

SyntheticPairMaker::SyntheticPairMaker(std::shared_ptr<const GeneratorModels> models)
    : models_(std::move(models)) {
  DepthRendererOptions human_options;
  human_options.cull_back_faces = models_->config.human_cull_back_faces;
  renderer_ = std::make_unique<DepthRenderer>(human_options);
  DepthRendererOptions robot_options;
  robot_options.cull_back_faces = models_->config.robot_cull_back_faces;
  robot_renderer_ = std::make_unique<DepthRenderer>(robot_options);
  robot_view_ = std::make_unique<RobotViewMaker>(models_->robot, robot_renderer_.get());
}

SyntheticPairMaker::~SyntheticPairMaker() = default;

CandidateStatus SyntheticPairMaker::make_candidate(uint64_t seed, Pair* pair) {
  const DatasetConfig& config = models_->config;

  // 1. The hand.
  Clock::time_point t = Clock::now();
  const HandSample hand = sample_hand(config.pose_sampler, seed);
  times_.add("sample", seconds_since(t));

  // 2. Pose it; the camera hangs on the forearm frame, which is the human world.
  t = Clock::now();
  pose_human_hand(*models_->human, hand.pose, &posed_);
  if (config.human_forearm) make_forearm_mesh(config.forearm, hand.pose.scale, &forearm_);
  const Camera camera = forearm_human_camera(Eigen::Isometry3d::Identity(), hand.camera_mount);
  times_.add("human_pose", seconds_since(t));

  // 3. Render the window holding the hand, add sensor noise, crop.
  t = Clock::now();
  const double min_depth_m = DepthRendererOptions{}.min_depth_m;
  cv::Rect window = human_window(camera, posed_.mesh, min_depth_m);
  if (config.human_forearm && !window.empty())
    window |= human_window(camera, forearm_, min_depth_m);
  if (window.empty()) {
    times_.add("human_render", seconds_since(t));
    return CandidateStatus::kHumanCropFailed;  // the hand is entirely outside the image
  }
  std::vector<MeshInstance> meshes = {MeshInstance{&posed_.mesh, Eigen::Isometry3f::Identity()}};
  if (config.human_forearm)
    meshes.push_back(MeshInstance{&forearm_, Eigen::Isometry3f::Identity()});
  renderer_->render_mm(camera, meshes, window, &depth_mm_);
  times_.add("human_render", seconds_since(t));
  if (config.sensor_noise_enabled) {
    t = Clock::now();
    apply_sensor_noise(config.sensor_noise, camera.intrinsics, window.tl(),
                       derive_sample_seed(seed, kNoiseStream, 0), &depth_mm_);
    times_.add("sensor_noise", seconds_since(t));
  }
  t = Clock::now();
  crop_hand(depth_mm_, window.tl(), config.human_crop, &crop_, &scratch_);
  times_.add("human_crop", seconds_since(t));
  if (!crop_.found) return CandidateStatus::kHumanCropFailed;

  // 4. The robot.
  const Eigen::Isometry3d T_camera_world = camera.T_world_camera.inverse();
  std::array<Eigen::Vector3d, kPairNumHumanKeypoints> keypoints_camera_m;
  for (int k = 0; k < kPairNumHumanKeypoints; ++k)
    keypoints_camera_m[k] = T_camera_world * posed_.keypoints_world_m[k];
  switch (robot_view_->make(keypoints_camera_m, pair, &times_)) {
    case RobotViewStatus::kOk: break;
    case RobotViewStatus::kRetargetRejected: return CandidateStatus::kRetargetRejected;
    case RobotViewStatus::kCropFailed: return CandidateStatus::kRobotCropFailed;
  }

  // 5. The human side of the pair.
  crop_.image.copyTo(pair->human_crop);
  for (int k = 0; k < kPairNumHumanKeypoints; ++k)
    pair->human_keypoints_camera_m[k] = keypoints_camera_m[k].cast<float>();
  pair->hand_angles_rad = effective_hand_angles(hand.pose);
  pair->hand_scale = hand.pose.scale;
  pair->T_world_wrist = hand.pose.T_world_wrist;
  pair->T_world_human_camera = camera.T_world_camera;
  pair->seed = seed;
  pair->origin = PairOrigin::kSynthetic;
  pair->frame_name.clear();
  return CandidateStatus::kAccepted;
}

SlotOutcome SyntheticPairMaker::make(int64_t shard, int64_t index, Pair* pair) {
  const DatasetConfig& config = models_->config;
  SlotOutcome outcome;
  for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
    const uint64_t seed = candidate_seed(config.seed, shard, index, attempt);
    switch (make_candidate(seed, pair)) {
      case CandidateStatus::kAccepted:
        pair->attempts = uint32_t(attempt + 1);
        outcome.accepted = true;
        return outcome;
      case CandidateStatus::kHumanCropFailed: ++outcome.rejected.human_crop; break;
      case CandidateStatus::kRetargetRejected: ++outcome.rejected.retarget; break;
      case CandidateStatus::kRobotCropFailed: ++outcome.rejected.robot_crop; break;
    }
  }
  throw Error(str("config '", config.origin, "': shard ", shard, " sample ", index, ": all ",
                  config.max_attempts, " candidates were rejected (", outcome.rejected.human_crop,
                  " without a hand in the human crop, ", outcome.rejected.retarget,
                  " over the fingertip error threshold, ", outcome.rejected.robot_crop,
                  " robot crop failures); check the camera mount, the crop and "
                  "retarget.reject_tip_error_mm, or raise max_attempts"));
}

ShardPlan synthetic_shard_plan(const DatasetConfig& config) {
  ShardPlan plan;
  plan.num_shards = config.num_shards;
  plan.split = [config](int64_t k) { return std::string(config.split_of(k)); };
  const int64_t capacity = config.samples_per_shard;
  plan.capacity = [capacity](int64_t) { return capacity; };
  plan.origin = pair_origin_name(PairOrigin::kSynthetic);
  plan.generator_config =
      config.yaml_text + input_files_record(config.mapping_path, config.robot_model, config.human_mesh_path);
  plan.legacy_generator_config = config.yaml_text;
  plan.write.deflate_level = config.deflate_level;
  return plan;
}

RunReport generate_dataset(const DatasetConfig& config, const std::string& out_dir,
                           const RunOptions& options) {
  const std::shared_ptr<const GeneratorModels> models = load_generator_models(config);
  return run_shards(synthetic_shard_plan(config),
                    [models] { return std::make_unique<SyntheticPairMaker>(models); }, out_dir,
                    options);
}

}  // namespace transteleop
