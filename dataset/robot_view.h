// The robot half of a pair, shared by the synthetic generator and the recording import: the
// human's 21 keypoints are retargeted to the robot (retargeter.h), the robot is posed (FK) and
// rendered from the frontal camera (render/camera.h frontal_robot_camera) into the window that
// the keypoint crop needs, and cropped around its keypoints (render/hand_crop.h
// crop_around_keypoints), which gives the keypoints' crop pixel coordinates.
//
// The keypoints are the mapping's robot points of BigHand Wrist and, per finger (TH FF MF RF LF),
// TIP, PIP, MCP (for the Shadow hand: rh_wrist, rh_thtip, rh_thmiddle, rh_thproximal, rh_fftip,
// rh_ffmiddle, rh_ffproximal, ...: the 16 keypoints of docs/paper_facts.md section 4). All 16 choose the
// crop box; the 15 without the wrist are stored (Pair::robot_keypoints_px).
//
// Model/data split: RobotPairModels is loaded once and shared read-only; a RobotViewMaker (a
// renderer reference, Ceres problem, FK buffers) belongs to one thread.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "dataset/hand_mapping.h"
#include "dataset/retargeter.h"
#include "dataset/sample.h"
#include "dataset/shard_runner.h"
#include "render/camera.h"
#include "render/depth_renderer.h"
#include "render/hand_crop.h"
#include "render/keypoint_crop.h"
#include "render/kinematics.h"
#include "render/robot_model.h"

namespace transteleop {

// How the robot image is made (dataset config `robot:` keys; docs/performance.md measures both).
struct RobotRenderOptions {
  // Tessellation of the URDF primitives (cylinders, spheres; the built-in hand is made of them)
  // around their axis: render/urdf_loader.h RobotLoadOptions::primitive_segments. The model's own
  // default is 24; at the 96x96 crop a finger spans ~8 crop pixels, and 8 segments keep the
  // polygon within 0.08 radius (< 0.3 crop px) of the circle at a ninth of the triangles.
  int primitive_segments = 8;
  // true: render the crop directly, n x n pixels through the keypoint box (render/hand_crop.h
  // keypoint_crop_camera + crop_keypoint_render); false: render the box at sensor resolution and
  // crop it with crop_around_keypoints (the exact frame crop, 5-10x the pixels).
  bool at_crop_resolution = true;
};

// The robot, its retargeting map and the warm-start seeds: loaded once, shared by the threads.
struct RobotPairModels {
  RobotModel robot;
  HandMapping mapping;
  RetargetOptions retarget;
  std::vector<Eigen::VectorXd> retarget_seeds;  // (n_dof) each; empty = neutral only
  KeypointCropOptions robot_crop;
  Camera camera = frontal_robot_camera();
  // Indices of the 16 keypoints into mapping.keypoints (BigHandKeypoint values), wrist first.
  std::array<int, 1 + kPairNumRobotKeypoints> keypoint_order{};
  // For each of TH FF MF RF LF, the mapping finger whose chain ends on that finger's TIP.
  std::array<int, kPairNumFingertips> finger_of_tip{};
  RobotRenderOptions render;
};

// Loads `robot_spec` (builtin:... or a URDF path, primitives tessellated as `render` says) and
// the mapping, and checks that the mapping
// gives 22 output joints and maps the 16 keypoints and the 5 fingertips (Error naming the
// mapping file otherwise). Seeds are left empty: set them with prototype seeds (generator.h).
std::shared_ptr<RobotPairModels> load_robot_pair_models(
    const std::string& robot_spec, const std::vector<std::string>& package_paths,
    const std::string& mapping_path, const RetargetOptions& retarget,
    const KeypointCropOptions& robot_crop, const RobotRenderOptions& render = {});

enum class RobotViewStatus { kOk, kRetargetRejected, kCropFailed };

class RobotViewMaker {
 public:
  // The renderer is the calling thread's (it must outlive this object).
  RobotViewMaker(std::shared_ptr<const RobotPairModels> models, DepthRenderer* renderer);

  // Retargets `human_keypoints_m` (any frame), renders and crops the robot, and fills the robot
  // fields of *pair: robot_crop, joints_rad, robot_keypoints_px, T_world_robot_camera,
  // retarget_tip_error_m, retarget_cost. Errors of the retargeting (degenerate palm) propagate.
  // Times go to *times under "retarget", "robot_render", "robot_crop".
  RobotViewStatus make(const std::array<Eigen::Vector3d, kPairNumHumanKeypoints>& human_keypoints_m,
                       Pair* pair, StageTimes* times);

  const RetargetResult& last_retarget() const { return result_; }

 private:
  std::shared_ptr<const RobotPairModels> models_;
  DepthRenderer* renderer_;
  std::unique_ptr<Retargeter> retargeter_;
  RetargetResult result_;
  LinkPoses link_poses_;
  std::vector<MeshInstance> instances_;
  TriangleMesh merged_;  // every visual in world coordinates: one draw call instead of ~50
  std::vector<Eigen::Vector3d> keypoints_world_;
  std::vector<Eigen::Vector2d> keypoints_px_;
  cv::Mat1f depth_mm_;
  CropResult crop_;
};

}  // namespace transteleop
