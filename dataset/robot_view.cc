#include "dataset/robot_view.h"

#include <chrono>

#include "core/error.h"
#include "render/robot_loader.h"

namespace transteleop {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Per finger TH FF MF RF LF: the BigHand TIP, PIP, MCP keypoints (robot tip, middle, proximal).
constexpr BigHandKeypoint kFingerKeypoints[kPairNumFingertips][3] = {
    {BigHandKeypoint::kTTIP, BigHandKeypoint::kTPIP, BigHandKeypoint::kTMCP},
    {BigHandKeypoint::kITIP, BigHandKeypoint::kIPIP, BigHandKeypoint::kIMCP},
    {BigHandKeypoint::kMTIP, BigHandKeypoint::kMPIP, BigHandKeypoint::kMMCP},
    {BigHandKeypoint::kRTIP, BigHandKeypoint::kRPIP, BigHandKeypoint::kRMCP},
    {BigHandKeypoint::kPTIP, BigHandKeypoint::kPPIP, BigHandKeypoint::kPMCP},
};

}  // namespace

std::shared_ptr<RobotPairModels> load_robot_pair_models(
    const std::string& robot_spec, const std::vector<std::string>& package_paths,
    const std::string& mapping_path, const RetargetOptions& retarget,
    const KeypointCropOptions& robot_crop, const RobotRenderOptions& render) {
  if (render.primitive_segments < 3)
    throw Error(str("robot render: primitive_segments must be >= 3, found ", render.primitive_segments));
  RobotLoadOptions load;
  load.package_path = package_paths;
  load.primitive_segments = render.primitive_segments;
  RobotModel robot = load_robot_model(robot_spec, load);
  HandMapping mapping = load_hand_mapping(mapping_path, robot);
  auto models = std::make_shared<RobotPairModels>(RobotPairModels{
      std::move(robot), std::move(mapping), retarget, {}, robot_crop, frontal_robot_camera(), {}, {},
      render});
  validate_keypoint_crop(robot_crop);

  const HandMapping& m = models->mapping;
  if (m.output_joint_names.size() != size_t(kPairNumJoints))
    throw Error(str("mapping '", m.source, "' gives ", m.output_joint_names.size(),
                    " output joints; the pair format stores ", kPairNumJoints,
                    " (docs/paper_facts.md section 3 order): list exactly 22 joints in output_joints"));
  auto require_mapped = [&](BigHandKeypoint k) {
    const int index = static_cast<int>(k);
    if (index >= int(m.keypoints.size()) || m.keypoints[index].link < 0)
      throw Error(str("mapping '", m.source, "' maps no robot point to keypoint '",
                      bighand_keypoint_name(k), "'; the pair's robot keypoints need Wrist and "
                      "every finger's MCP, PIP and TIP"));
    return index;
  };
  models->keypoint_order[0] = require_mapped(BigHandKeypoint::kWrist);
  for (int f = 0; f < kPairNumFingertips; ++f) {
    for (int part = 0; part < 3; ++part)
      models->keypoint_order[1 + 3 * f + part] = require_mapped(kFingerKeypoints[f][part]);
    models->finger_of_tip[f] = -1;
    for (size_t i = 0; i < m.fingers.size(); ++i)
      if (m.fingers[i].chain.back() == kFingerKeypoints[f][0]) models->finger_of_tip[f] = int(i);
    if (models->finger_of_tip[f] < 0)
      throw Error(str("mapping '", m.source, "' has no finger whose chain ends on '",
                      bighand_keypoint_name(kFingerKeypoints[f][0]),
                      "'; the pair records one fingertip error per finger TH FF MF RF LF"));
  }
  return models;
}

RobotViewMaker::RobotViewMaker(std::shared_ptr<const RobotPairModels> models, DepthRenderer* renderer)
    : models_(std::move(models)), renderer_(renderer) {
  TT_CHECK(models_ != nullptr && renderer_ != nullptr, "null models or renderer");
  retargeter_ = std::make_unique<Retargeter>(models_->robot, models_->mapping, models_->retarget);
  if (!models_->retarget_seeds.empty()) retargeter_->set_seeds(models_->retarget_seeds);
}

RobotViewStatus RobotViewMaker::make(
    const std::array<Eigen::Vector3d, kPairNumHumanKeypoints>& human_keypoints_m, Pair* pair,
    StageTimes* times) {
  const RobotPairModels& m = *models_;

  // 1. Retarget.
  Clock::time_point t = Clock::now();
  result_ = retargeter_->retarget(human_keypoints_m);
  times->add("retarget", seconds_since(t));
  if (result_.rejected) return RobotViewStatus::kRetargetRejected;

  // 2. Pose the robot (world = its root link: the forearm at the origin, pointing up) and project
  //    its keypoints into the frontal camera.
  t = Clock::now();
  forward_kinematics(m.robot, result_.q, &link_poses_);
  robot_mesh_instances(m.robot, link_poses_, Eigen::Isometry3d::Identity(), &instances_);
  // llvmpipe pays a fixed cost per draw call, and the robot has one instance per link visual:
  // draw them as one mesh, vertices moved to the world here.
  merged_.vertices.clear();
  merged_.triangles.clear();
  for (const MeshInstance& instance : instances_) {
    const int base = int(merged_.vertices.size());
    for (const Eigen::Vector3f& v : instance.mesh->vertices)
      merged_.vertices.push_back(instance.T_world_mesh * v);
    for (const Eigen::Vector3i& t : instance.mesh->triangles)
      merged_.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  }
  const std::vector<MeshInstance> merged = {MeshInstance{&merged_, Eigen::Isometry3f::Identity()}};
  keypoints_world_.resize(m.keypoint_order.size());
  for (size_t k = 0; k < m.keypoint_order.size(); ++k) {
    const RobotPoint& point = m.mapping.keypoints[size_t(m.keypoint_order[k])];
    keypoints_world_[k] = link_poses_[size_t(point.link)] * point.point_link;
  }
  keypoints_px_ = project_keypoints_px(m.camera, keypoints_world_);

  // 3. Render: the crop directly (n x n through the keypoint box), or the box's window of the
  //    sensor frame (clipped to it; everything outside is background in the keypoint crop
  //    anyway, so this crops exactly like a full-frame render).
  const CropBox box = keypoint_crop_box(keypoints_px_, m.robot_crop.padding_px);
  const CameraIntrinsics& k = m.camera.intrinsics;
  const cv::Rect frame(0, 0, k.width_px, k.height_px);
  const cv::Rect window = cv::Rect(box.x_px, box.y_px, box.size_px, box.size_px) & frame;
  if (window.empty()) {
    times->add("robot_render", seconds_since(t));
    return RobotViewStatus::kCropFailed;
  }
  const int n = m.robot_crop.output_size_px;
  if (m.render.at_crop_resolution) {
    renderer_->render_mm(keypoint_crop_camera(m.camera, box, n), merged, cv::Rect(0, 0, n, n),
                         &depth_mm_);
  } else {
    renderer_->render_mm(m.camera, merged, window, &depth_mm_);
  }
  times->add("robot_render", seconds_since(t));

  // 4. Crop around the keypoints.
  t = Clock::now();
  if (m.render.at_crop_resolution) {
    crop_keypoint_render(depth_mm_, box, k, keypoints_px_, m.robot_crop, &crop_);
  } else {
    crop_around_keypoints(depth_mm_, window.tl(), keypoints_px_, m.robot_crop, &crop_);
  }
  times->add("robot_crop", seconds_since(t));
  if (!crop_.found) return RobotViewStatus::kCropFailed;

  crop_.image.copyTo(pair->robot_crop);
  for (int k = 0; k < kPairNumRobotKeypoints; ++k)
    pair->robot_keypoints_px[k] = crop_.keypoints_crop_px[size_t(k + 1)].cast<float>();
  for (int j = 0; j < kPairNumJoints; ++j) pair->joints_rad[j] = float(result_.joints_rad[j]);
  for (int f = 0; f < kPairNumFingertips; ++f)
    pair->retarget_tip_error_m[f] = float(1e-3 * result_.tip_errors_mm[size_t(m.finger_of_tip[f])]);
  pair->retarget_cost = float(result_.cost);
  pair->T_world_robot_camera = m.camera.T_world_camera;
  return RobotViewStatus::kOk;
}

}  // namespace transteleop
