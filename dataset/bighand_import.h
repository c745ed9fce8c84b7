// Real recordings -> shards: human depth frames laid out like BigHand2.2M, retargeted and
// paired with rendered robot images.
//
// Layout: a label file with one frame per line,
//     <frame name> x1 y1 z1 x2 y2 z2 ... x21 y21 z21
// (whitespace-separated; the 21 keypoints in BigHand order, render/human_hand_joints.h, in the
// depth camera's frame, millimetres), and a directory of 16-bit single-channel depth PNGs in mm,
// one per frame, named by the frame name (BigHand: image_D00000001.png). Empty lines and lines
// starting with '#' are skipped.
//
// Per frame: read the PNG, crop the hand with render/hand_crop.h crop_hand on the full sensor
// frame (the same function as for synthetic renders and for the live camera), retarget the
// keypoints and render and crop the robot (robot_view.h), and write the pair: human keypoints
// converted to metres (camera frame), human pose parameters NaN, T_world_human_camera = identity
// (the world of a recording is its camera frame), seed = the frame's index in the label file.
// A frame whose hand is not found or whose retargeting is rejected is dropped and counted
// (rejected_* attributes); frames are otherwise kept in label-file order, frames_per_shard per
// shard (the last shard holds the rest).
//
// Import config (YAML, strict):
//   frames_per_shard: 1000
//   split: {fractions: {train: 0.9, val: 0.05, test: 0.05}}   # or ranges, over the shards
//   deflate_level: 1
//   camera: {fx_px: 475.066, fy_px: 475.066, cx_px: 315.945, cy_px: 245.287,
//            width_px: 640, height_px: 480}                    # the recording's intrinsics
//   robot: {model: builtin:shadow_e_right, package_paths: [], mapping: <file>,   # required mapping
//           cull_back_faces: true, primitive_segments: 8, render_at_crop_resolution: true}
//                              # the robot image is made as in dataset_config.h (robot_view.h)
//   human: {mesh: ""}          # the human hand model, for the retargeting's prototype seeds
//   retarget: {...}  human_crop: {...}  robot_crop: {...}      # as in dataset_config.h
// The text stored in every shard (generator_config) is the config followed by a comment line
// naming the label file, its frame count and its CRC-32, so a rerun over a changed label file
// does not mistake old shards for its own, then the lines of input_files_record (dataset_config.h:
// the mapping, a URDF, a human mesh).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dataset/dataset_config.h"
#include "dataset/shard_runner.h"
#include "render/camera.h"
#include "render/hand_crop.h"
#include "render/keypoint_crop.h"

namespace transteleop {

struct BigHandFrame {
  std::string name;  // the depth PNG's file name
  std::array<Eigen::Vector3d, kPairNumHumanKeypoints> keypoints_mm;  // camera frame
};

// Parses a label file. Throws Error naming the file and line for a line with a field count other
// than 1 + 63, a value that is not a finite number, or a name longer than 63 bytes.
std::vector<BigHandFrame> read_bighand_labels(const std::string& path);
// Writes frames in the same layout (for tests and for converting other sources); %.3f mm.
void write_bighand_labels(const std::string& path, const std::vector<BigHandFrame>& frames);

struct BigHandImportConfig {
  std::string yaml_text, origin, base_dir;
  int64_t frames_per_shard = 1000;
  SplitSpec split;
  int deflate_level = 1;
  CameraIntrinsics camera = sr300_depth_intrinsics();
  std::string robot_model = "builtin:shadow_e_right";
  std::vector<std::string> package_paths;
  std::string mapping_path;
  bool robot_cull_back_faces = true;  // these two as in dataset_config.h
  RobotRenderOptions robot_render;
  std::string human_mesh_path;
  RetargetOptions retarget;
  HandCropOptions human_crop;
  KeypointCropOptions robot_crop;
};
BigHandImportConfig load_bighand_import_config(const std::string& path);
BigHandImportConfig parse_bighand_import_config(const std::string& yaml_text,
                                                const std::string& origin,
                                                const std::string& base_dir);

struct BigHandImportPlan {
  std::vector<BigHandFrame> frames;
  int64_t num_shards = 0;
  ShardRange split_ranges[3];
};
// Reads the labels and lays the frames out in shards.
BigHandImportPlan plan_bighand_import(const BigHandImportConfig& config,
                                      const std::string& labels_path);

// Imports shards `options.shards` (of plan.num_shards; parse_shard_range) into out_dir. A depth
// PNG that is missing or not 16-bit throws Error naming it (the run stops: the layout is wrong).
RunReport import_bighand(const BigHandImportConfig& config, const std::string& labels_path,
                         const std::string& depth_dir, const std::string& out_dir,
                         const RunOptions& options);

}  // namespace transteleop
