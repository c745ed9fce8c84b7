// A tiny dataset in the BigHand2.2M layout, made by rendering the human hand model: 16-bit depth
// PNGs (SR300 intrinsics, as BigHand's) and a label file with the keypoints the renders show.
// Frames: the first `poses` sampler prototypes, then one empty frame (no hand: its crop fails)
// and one frame whose labels are degenerate (all keypoints on one spot: it cannot be retargeted).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "dataset/bighand_import.h"
#include "dataset/pose_sampler.h"
#include "render/camera.h"
#include "render/depth_png.h"
#include "render/depth_renderer.h"
#include "render/human_hand_model.h"
#include "render/human_hand_skinning.h"

namespace transteleop::testing {

struct BigHandLayout {
  std::string labels, depth_dir;
  std::vector<BigHandFrame> frames;  // as written (the parsed values, %.3f mm)
  int hand_frames = 0;               // frames 0 .. hand_frames - 1 show a hand
};

inline BigHandLayout make_bighand_layout(const std::string& dir, int poses) {
  BigHandLayout layout;
  layout.depth_dir = dir + "/depth";
  layout.labels = dir + "/Training_Annotation.txt";
  std::filesystem::create_directories(layout.depth_dir);
  const HumanHandModel model = HumanHandModel::load(default_human_hand_path(HandSide::kRight), HandSide::kRight);
  DepthRenderer renderer;
  PosedHand posed;
  std::vector<BigHandFrame> frames;
  for (int p = 0; p < poses; ++p) {
    HandPose pose = prototype_pose(p % int(pose_prototypes().size()));
    pose_human_hand(model, pose, &posed);
    ForearmCameraMount mount;
    mount.azimuth_rad = 0.1 * p;
    const Camera camera = forearm_human_camera(pose.T_world_wrist, mount);
    const cv::Mat1f depth = renderer.render_mm(camera, {MeshInstance{&posed.mesh, Eigen::Isometry3f::Identity()}});
    BigHandFrame frame;
    char name[64];
    std::snprintf(name, sizeof(name), "image_D%08d.png", p + 1);
    frame.name = name;
    const Eigen::Isometry3d T_camera_world = camera.T_world_camera.inverse();
    for (int k = 0; k < kNumBigHandKeypoints; ++k)
      frame.keypoints_mm[k] = 1000.0 * (T_camera_world * posed.keypoints_world_m[k]);
    write_depth_png_mm(layout.depth_dir + "/" + frame.name, depth);
    frames.push_back(frame);
  }
  layout.hand_frames = poses;
  BigHandFrame empty = frames.front();
  empty.name = "image_D_empty.png";
  write_depth_png_mm(layout.depth_dir + "/" + empty.name, cv::Mat1f(480, 640, 0.0f));
  frames.push_back(empty);
  BigHandFrame degenerate = frames.front();
  degenerate.name = "image_D_degenerate.png";
  for (auto& k : degenerate.keypoints_mm) k = frames.front().keypoints_mm[0];
  std::filesystem::copy_file(layout.depth_dir + "/" + frames.front().name,
                             layout.depth_dir + "/" + degenerate.name,
                             std::filesystem::copy_options::overwrite_existing);
  frames.push_back(degenerate);
  write_bighand_labels(layout.labels, frames);
  layout.frames = read_bighand_labels(layout.labels);
  return layout;
}

// An import config for the layout: `frames_per_shard` frames per shard, shards split train /
// val / test by the given ranges text.
inline std::string bighand_import_config_text(int frames_per_shard, const std::string& split) {
  return "frames_per_shard: " + std::to_string(frames_per_shard) + "\nsplit: " + split +
         "\nrobot: {mapping: " + std::string(TT_SOURCE_DIR) + "/configs/robots/shadow_e_right.yaml}\n";
}

}  // namespace transteleop::testing
