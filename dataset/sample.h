// One paired sample of the dataset: what the human's forearm camera sees, what the robot's frontal
// camera sees when the robot hand takes the retargeted pose, and everything needed to relate the
// two (joints, keypoints, camera poses, how well the retargeting did, how to regenerate it).
//
// A Pair holds exactly what a shard stores (shard_format.h), in the stored element types, so a
// write + read round trip gives back the same values bit for bit.
//
// The alpha map of docs/paper_facts.md section 2 (the per-pixel weight of the reconstruction loss) is a
// function of the 15 robot keypoints; alpha_map() computes it (the trainer calls it too).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace transteleop {

inline constexpr int kPairCropSizePx = 96;       // both crops are (96, 96)
inline constexpr int kPairNumJoints = 22;        // docs/paper_facts.md section 3 order
inline constexpr int kPairNumRobotKeypoints = 15;  // TH FF MF RF LF x tip, middle, proximal
inline constexpr int kPairNumHumanKeypoints = 21;  // BigHand order (human_hand_joints.h)
inline constexpr int kPairNumHandAngles = 20;      // HandPose::angles_rad (hand_pose.h)
inline constexpr int kPairNumFingertips = 5;       // TH FF MF RF LF
inline constexpr int kPairFrameNameBytes = 64;     // stored as a fixed-size, NUL-padded string

// Where the human side of a pair came from.
enum class PairOrigin : uint8_t {
  kSynthetic = 0,  // pose sampler + human hand model + renderer
  kRecording = 1,  // a real depth recording (BigHand2.2M layout, bighand_import.h)
};
const char* pair_origin_name(PairOrigin origin);  // "synthetic", "recording"

struct Pair {
  // Human depth crop from the forearm camera, (96, 96) CV_32F in [-1, 1], background +1
  // (render/hand_crop.h). Owned: a Pair made by make_empty_pair() or read from a shard holds its
  // own continuous buffers (clone() when copying a Pair whose crops you will modify).
  cv::Mat1f human_crop;
  // Robot depth crop from the frontal camera, (96, 96), same encoding.
  cv::Mat1f robot_crop;

  // The robot's 22 finger joints (docs/paper_facts.md section 3 order), rad.
  std::array<float, kPairNumJoints> joints_rad{};
  // The 15 robot keypoints (TH FF MF RF LF, each tip, middle, proximal; the wrist dropped) in
  // robot-crop pixel coordinates (u = column, v = row; OpenCV convention: pixel (u, v) is centred
  // on integer (u, v)). May lie outside [0, 96) when a keypoint is outside the crop.
  std::array<Eigen::Vector2f, kPairNumRobotKeypoints> robot_keypoints_px{};

  // The human's 21 keypoints (BigHand order) in the forearm camera's optical frame (x right, y
  // down, z forward), metres.
  std::array<Eigen::Vector3f, kPairNumHumanKeypoints> human_keypoints_camera_m{};
  // The human pose parameters (render/hand_pose.h): 20 angles indexed by HandDof, the per-person
  // scale and the wrist pose. A recording has no pose parameters: angles and scale are NaN, and
  // T_world_wrist is the identity (its world frame is the camera frame, see below).
  std::array<double, kPairNumHandAngles> hand_angles_rad{};
  double hand_scale = 1.0;
  Eigen::Isometry3d T_world_wrist = Eigen::Isometry3d::Identity();

  // The two cameras (optical frames, render/camera.h). The human and the robot worlds are two
  // different worlds: the robot's has the forearm at the origin pointing up (docs/paper_facts.md
  // section 4); the human's is the hand model's world (for recordings: the camera frame itself).
  Eigen::Isometry3d T_world_human_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_robot_camera = Eigen::Isometry3d::Identity();

  // Retargeting quality: the distance between each robot fingertip and its (rescaled) human
  // goal, metres, TH FF MF RF LF; and the final Ceres cost.
  std::array<float, kPairNumFingertips> retarget_tip_error_m{};
  float retarget_cost = 0.0f;

  // The seed the pair was generated from (generator.h: derive_sample_seed); with the generator
  // config it regenerates the pair. For recordings: the frame's line index in the label file.
  uint64_t seed = 0;
  // How many candidates were drawn for this slot (1 = the first was accepted; rejected ones are
  // counted in the shard's attributes).
  uint32_t attempts = 1;
  PairOrigin origin = PairOrigin::kSynthetic;
  // The recording's frame name (BigHand: the depth image's file name); "" for synthetic pairs.
  // At most kPairFrameNameBytes - 1 bytes.
  std::string frame_name;
};

// A Pair with both crops allocated (96, 96) and filled with the background value +1, every
// other field zero / identity.
Pair make_empty_pair();

// TT_CHECKs (programmer error) that the crops are (96, 96), continuous, and the frame name fits.
void check_pair_shape(const Pair& pair);

// The reconstruction-loss weight map of docs/paper_facts.md section 2, (96, 96) in [0, 1]:
// each keypoint is rounded to the nearest pixel and, with its 8 neighbours (+-1 px), clipped to the
// image (coordinates clamped into [0, 95]), giving 135 points; for each pixel, d = Euclidean
// distance (pixels) to the nearest of those points and alpha = 1 - d / max_over_image(d).
// So the keypoints and their neighbours get 1 and the pixel farthest from every keypoint gets 0.
// Non-finite keypoints are skipped; with no finite keypoint at all the map is all 1.
cv::Mat1f alpha_map(const std::array<Eigen::Vector2f, kPairNumRobotKeypoints>& keypoints_px);

}  // namespace transteleop
