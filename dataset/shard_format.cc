#include "dataset/shard_format.h"

#include <array>
#include <bit>
#include <cstring>

#include "core/error.h"
#include "render/hand_pose.h"
#include "render/human_hand_joints.h"

#ifndef TT_SOURCE_REVISION
#define TT_SOURCE_REVISION "unknown"
#endif

namespace transteleop {

// The packed bytes are the host's bytes; the schema says little-endian.
static_assert(std::endian::native == std::endian::little, "shards assume a little-endian host");
// The keypoint arrays are packed as flat float arrays.
static_assert(sizeof(Eigen::Vector2f) == 2 * sizeof(float) && sizeof(Eigen::Vector3f) == 3 * sizeof(float));
static_assert(kPairNumHumanKeypoints == kNumBigHandKeypoints && kPairNumHandAngles == kNumHandDofs);

namespace {

template <typename T>
void put(uint8_t* out, const T* values, size_t n) {
  std::memcpy(out, values, n * sizeof(T));
}
template <typename T>
void get(const uint8_t* in, T* values, size_t n) {
  std::memcpy(values, in, n * sizeof(T));
}

// 4x4 homogeneous matrix, row-major (numpy's T[i, j] = row i, column j).
void put_pose(uint8_t* out, const Eigen::Isometry3d& T) {
  double m[16];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[4 * r + c] = T.matrix()(r, c);
  put(out, m, 16);
}
void get_pose(const uint8_t* in, Eigen::Isometry3d* T) {
  double m[16];
  get(in, m, 16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T->matrix()(r, c) = m[4 * r + c];
}

void put_crop(uint8_t* out, const cv::Mat1f& crop) {
  TT_CHECK(crop.rows == kPairCropSizePx && crop.cols == kPairCropSizePx && crop.isContinuous(),
           "crop must be a continuous 96x96 image");
  put(out, crop.ptr<float>(0), kPairCropSizePx * kPairCropSizePx);
}
void get_crop(const uint8_t* in, cv::Mat1f* crop) {
  if (crop->rows != kPairCropSizePx || crop->cols != kPairCropSizePx || !crop->isContinuous() ||
      crop->u == nullptr || crop->u->refcount > 1) {
    *crop = cv::Mat1f(kPairCropSizePx, kPairCropSizePx);  // never write into a shared buffer
  }
  get(in, crop->ptr<float>(0), kPairCropSizePx * kPairCropSizePx);
}

constexpr int kCrop = kPairCropSizePx;

const std::vector<ShardField>& field_table() {
  static const std::vector<ShardField> fields = {
      {"human_crop", ShardElementType::kFloat32, {kCrop, kCrop}, 1,
       "human depth crop from the forearm camera, [-1, 1], background +1 (render/hand_crop.h)",
       [](const Pair& p, uint8_t* o) { put_crop(o, p.human_crop); },
       [](const uint8_t* i, Pair* p) { get_crop(i, &p->human_crop); }},
      {"robot_crop", ShardElementType::kFloat32, {kCrop, kCrop}, 1,
       "robot depth crop from the frontal camera, [-1, 1], background +1",
       [](const Pair& p, uint8_t* o) { put_crop(o, p.robot_crop); },
       [](const uint8_t* i, Pair* p) { get_crop(i, &p->robot_crop); }},
      {"joints_rad", ShardElementType::kFloat32, {kPairNumJoints}, 64,
       "robot finger joints, rad, order of attribute joint_names (docs/paper_facts.md section 3)",
       [](const Pair& p, uint8_t* o) { put(o, p.joints_rad.data(), kPairNumJoints); },
       [](const uint8_t* i, Pair* p) { get(i, p->joints_rad.data(), kPairNumJoints); }},
      {"robot_keypoints_px", ShardElementType::kFloat32, {kPairNumRobotKeypoints, 2}, 64,
       "robot keypoints (attribute robot_keypoint_names) in robot-crop pixels (u = column, "
       "v = row, pixel centres at integers)",
       [](const Pair& p, uint8_t* o) { put(o, p.robot_keypoints_px[0].data(), 2 * kPairNumRobotKeypoints); },
       [](const uint8_t* i, Pair* p) { get(i, p->robot_keypoints_px[0].data(), 2 * kPairNumRobotKeypoints); }},
      {"human_keypoints_camera_m", ShardElementType::kFloat32, {kPairNumHumanKeypoints, 3}, 64,
       "human keypoints (BigHand order, attribute human_keypoint_names) in the forearm camera's "
       "optical frame (x right, y down, z forward), metres",
       [](const Pair& p, uint8_t* o) { put(o, p.human_keypoints_camera_m[0].data(), 3 * kPairNumHumanKeypoints); },
       [](const uint8_t* i, Pair* p) { get(i, p->human_keypoints_camera_m[0].data(), 3 * kPairNumHumanKeypoints); }},
      {"hand_angles_rad", ShardElementType::kFloat64, {kPairNumHandAngles}, 64,
       "human hand pose angles, rad, order of attribute hand_angle_names (render/hand_pose.h); "
       "NaN for recordings",
       [](const Pair& p, uint8_t* o) { put(o, p.hand_angles_rad.data(), kPairNumHandAngles); },
       [](const uint8_t* i, Pair* p) { get(i, p->hand_angles_rad.data(), kPairNumHandAngles); }},
      {"hand_scale", ShardElementType::kFloat64, {}, 64,
       "human hand scale about the wrist (1 = the mesh's size); NaN for recordings",
       [](const Pair& p, uint8_t* o) { put(o, &p.hand_scale, 1); },
       [](const uint8_t* i, Pair* p) { get(i, &p->hand_scale, 1); }},
      {"T_world_wrist", ShardElementType::kFloat64, {4, 4}, 64,
       "human wrist frame -> human world, 4x4 row-major, metres; identity for recordings",
       [](const Pair& p, uint8_t* o) { put_pose(o, p.T_world_wrist); },
       [](const uint8_t* i, Pair* p) { get_pose(i, &p->T_world_wrist); }},
      {"T_world_human_camera", ShardElementType::kFloat64, {4, 4}, 64,
       "forearm camera optical frame -> human world, 4x4 row-major, metres",
       [](const Pair& p, uint8_t* o) { put_pose(o, p.T_world_human_camera); },
       [](const uint8_t* i, Pair* p) { get_pose(i, &p->T_world_human_camera); }},
      {"T_world_robot_camera", ShardElementType::kFloat64, {4, 4}, 64,
       "frontal camera optical frame -> robot world (forearm at the origin, pointing up), 4x4 "
       "row-major, metres",
       [](const Pair& p, uint8_t* o) { put_pose(o, p.T_world_robot_camera); },
       [](const uint8_t* i, Pair* p) { get_pose(i, &p->T_world_robot_camera); }},
      {"retarget_tip_error_m", ShardElementType::kFloat32, {kPairNumFingertips}, 64,
       "retargeting: distance of each robot fingertip (TH FF MF RF LF) to its goal, metres",
       [](const Pair& p, uint8_t* o) { put(o, p.retarget_tip_error_m.data(), kPairNumFingertips); },
       [](const uint8_t* i, Pair* p) { get(i, p->retarget_tip_error_m.data(), kPairNumFingertips); }},
      {"retarget_cost", ShardElementType::kFloat32, {}, 64,
       "retargeting: final cost of the IK problem",
       [](const Pair& p, uint8_t* o) { put(o, &p.retarget_cost, 1); },
       [](const uint8_t* i, Pair* p) { get(i, &p->retarget_cost, 1); }},
      {"seed", ShardElementType::kUint64, {}, 64,
       "the seed the pair was generated from (recordings: the frame's line index)",
       [](const Pair& p, uint8_t* o) { put(o, &p.seed, 1); },
       [](const uint8_t* i, Pair* p) { get(i, &p->seed, 1); }},
      {"attempts", ShardElementType::kUint32, {}, 64,
       "candidates drawn for this slot (1 = the first one was accepted)",
       [](const Pair& p, uint8_t* o) { put(o, &p.attempts, 1); },
       [](const uint8_t* i, Pair* p) { get(i, &p->attempts, 1); }},
      {"origin", ShardElementType::kUint8, {}, 64,
       "0 = synthetic, 1 = recording",
       [](const Pair& p, uint8_t* o) { *o = static_cast<uint8_t>(p.origin); },
       [](const uint8_t* i, Pair* p) { p->origin = static_cast<PairOrigin>(*i); }},
      {"frame_name", ShardElementType::kFixedString, {}, 64,
       "the recording's frame name, NUL-padded; empty for synthetic pairs",
       [](const Pair& p, uint8_t* o) {
         TT_CHECK(p.frame_name.size() < static_cast<size_t>(kPairFrameNameBytes), "frame name too long");
         std::memset(o, 0, kPairFrameNameBytes);
         std::memcpy(o, p.frame_name.data(), p.frame_name.size());
       },
       [](const uint8_t* i, Pair* p) {
         p->frame_name.assign(reinterpret_cast<const char*>(i), strnlen(reinterpret_cast<const char*>(i), kPairFrameNameBytes));
       }},
  };
  return fields;
}

}  // namespace

size_t shard_element_bytes(ShardElementType type) {
  switch (type) {
    case ShardElementType::kFloat32: return 4;
    case ShardElementType::kFloat64: return 8;
    case ShardElementType::kUint8: return 1;
    case ShardElementType::kUint32: return 4;
    case ShardElementType::kUint64: return 8;
    case ShardElementType::kFixedString: return kPairFrameNameBytes;
  }
  TT_CHECK(false, "unknown element type");
}

const char* shard_element_type_name(ShardElementType type) {
  switch (type) {
    case ShardElementType::kFloat32: return "float32";
    case ShardElementType::kFloat64: return "float64";
    case ShardElementType::kUint8: return "uint8";
    case ShardElementType::kUint32: return "uint32";
    case ShardElementType::kUint64: return "uint64";
    case ShardElementType::kFixedString: return "S64";
  }
  return "?";
}

size_t ShardField::elements() const {
  size_t n = 1;
  for (int d : sample_shape) n *= static_cast<size_t>(d);
  return n;
}

size_t ShardField::bytes() const { return elements() * shard_element_bytes(type); }

std::span<const ShardField> shard_fields() { return field_table(); }

size_t packed_sample_bytes() {
  size_t n = 0;
  for (const ShardField& f : shard_fields()) n += f.bytes();
  return n;
}

void pack_sample(const Pair& pair, std::vector<uint8_t>* bytes) {
  bytes->resize(packed_sample_bytes());
  uint8_t* out = bytes->data();
  for (const ShardField& f : shard_fields()) {
    f.pack(pair, out);
    out += f.bytes();
  }
}

uint32_t sample_checksum(const Pair& pair) {
  std::vector<uint8_t> bytes;
  pack_sample(pair, &bytes);
  return crc32_update(0, bytes.data(), bytes.size());
}

RejectCounts& RejectCounts::operator+=(const RejectCounts& other) {
  retarget += other.retarget;
  human_crop += other.human_crop;
  robot_crop += other.robot_crop;
  return *this;
}

const char* build_source_revision() { return TT_SOURCE_REVISION; }

std::vector<std::string> pair_joint_names() {
  return {"FFJ4", "FFJ3", "FFJ2", "FFJ1", "LFJ5", "LFJ4", "LFJ3", "LFJ2",
          "LFJ1", "MFJ4", "MFJ3", "MFJ2", "MFJ1", "RFJ4", "RFJ3", "RFJ2",
          "RFJ1", "THJ5", "THJ4", "THJ3", "THJ2", "THJ1"};
}

std::vector<std::string> pair_robot_keypoint_names() {
  std::vector<std::string> names;
  for (const char* finger : {"TH", "FF", "MF", "RF", "LF"})
    for (const char* part : {"tip", "middle", "proximal"}) names.push_back(str(finger, part));
  return names;
}

std::vector<std::string> pair_human_keypoint_names() {
  std::vector<std::string> names;
  for (int k = 0; k < kNumBigHandKeypoints; ++k)
    names.push_back(bighand_keypoint_name(static_cast<BigHandKeypoint>(k)));
  return names;
}

std::vector<std::string> pair_hand_angle_names() {
  std::vector<std::string> names;
  for (int d = 0; d < kNumHandDofs; ++d) names.push_back(hand_dof_name(static_cast<HandDof>(d)));
  return names;
}

}  // namespace transteleop
