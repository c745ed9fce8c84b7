// transteleop render: one robot or human hand frame at given joints, to PNGs (16-bit depth in mm
// and a false-colour view, full frame and 96x96 crop) and a JSON summary on stdout.
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/text_match.h"
#include "render/depth_png.h"
#include "render/depth_renderer.h"
#include "render/human_hand_model.h"
#include "render/human_hand_skinning.h"
#include "render/joint_values.h"
#include "render/kinematics.h"
#include "render/render_config.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"

namespace transteleop {
namespace {

// The crop as a depth image in mm (background 0), so it is viewed and stored like a frame.
cv::Mat1f crop_to_mm(const CropResult& crop) {
  cv::Mat1f mm(crop.image.size(), 0.0f);
  for (int r = 0; r < mm.rows; ++r)
    for (int c = 0; c < mm.cols; ++c)
      if (crop.image(r, c) < 1.0f) mm(r, c) = static_cast<float>(crop.window.to_mm(crop.image(r, c)));
  return mm;
}

HandPose parse_human_pose(const std::string& text, double scale) {
  HandPose pose;
  pose.scale = scale;
  std::vector<std::string> names;
  for (int d = 0; d < kNumHandDofs; ++d) names.push_back(hand_dof_name(static_cast<HandDof>(d)));
  for (const JointAssignment& a : parse_joint_assignments(text)) {
    const auto dof = hand_dof_from_name(a.joint);
    if (!dof) throw Error(str("--pose: unknown hand parameter '", a.joint, "'", did_you_mean(a.joint, names)));
    pose[*dof] = a.value;
  }
  return pose;
}

// Robot keypoints for the crop box: the Shadow keypoint links when the model has them,
// otherwise every link that carries a visual (any URDF hand).
std::vector<Eigen::Vector3d> robot_keypoints_world(const RobotModel& model, const LinkPoses& poses) {
  std::vector<Eigen::Vector3d> points;
  bool shadow = true;
  for (const std::string& name : shadow_keypoint_link_names()) shadow &= model.find_link(name) >= 0;
  if (shadow) {
    for (const std::string& name : shadow_keypoint_link_names())
      points.push_back(poses[model.find_link(name)].translation());
  } else {
    for (int l = 0; l < model.num_links(); ++l)
      if (!model.link(l).visuals.empty()) points.push_back(poses[l].translation());
  }
  return points;
}

std::string json_box(const CropResult& c) {
  return str("{\"x_px\": ", c.geometry.box.x_px, ", \"y_px\": ", c.geometry.box.y_px,
             ", \"size_px\": ", c.geometry.box.size_px, "}");
}

}  // namespace

int run_render_command(int argc, char** argv) {
  ArgParser p("transteleop render",
              "Render a robot hand (frontal robot camera) or the human hand (forearm SR300-like camera)\n"
              "at given joints: writes HAND_depth.png (16-bit, mm), HAND_view.png (false colour),\n"
              "HAND_crop_depth.png and HAND_crop_view.png (the 96x96 network crop) into --out,\n"
              "and prints a JSON summary (crop box, depth window, keypoints in crop pixels).");
  p.option("hand", "robot|human", "which hand to render", "robot");
  p.option("model", "MODEL", "robot model: builtin:shadow_e_right or a URDF path", kShadowBuiltinSpec);
  p.repeated("package-path", "DIR", "where package:// URIs are looked up (before $ROS_PACKAGE_PATH)");
  p.option("joints", "NAME=VAL,...", "robot joint values in rad (unset joints 0)");
  p.option("pose", "NAME=VAL,...",
           "human hand angles in rad, e.g. index_pip_flexion=1.2,thumb_cmc_abduction=0.4 "
           "(names: render/hand_pose.h)");
  p.option("scale", "S", "human hand scale (0.85..1.15)", "1");
  p.option("side", "right|left", "human hand side", "right");
  p.option("config", "YAML", "render config (camera mount, sensor noise, crops); "
           "default: built-in values, as in configs/render/default.yaml");
  p.flag("no-noise", "do not apply the sensor noise model to the human image");
  p.option("seed", "N", "seed of the sensor noise", "1");
  p.flag("strict", "reject robot joint values outside the limits instead of clamping");
  p.option("out", "DIR", "output directory", "out/render");
  if (!p.parse(argc, argv)) return p.exit_code();

  const std::string hand = p.get("hand");
  if (hand != "robot" && hand != "human")
    throw Error(str("--hand expects 'robot' or 'human', found '", hand, "'"));
  RenderConfig config = p.has("config") ? read_render_config(ConfigReader::load(p.get("config")))
                                        : read_render_config(ConfigReader::parse("", "built-in defaults"));
  const std::filesystem::path out = p.get("out");
  std::filesystem::create_directories(out);

  DepthRenderer renderer;
  Camera camera;
  cv::Mat1f depth_mm;
  CropResult crop;
  std::vector<std::string> warnings;
  if (hand == "robot") {
    RobotLoadOptions load;
    load.package_path = p.all("package-path");
    const RobotModel model = load_robot_model(p.get("model"), load);
    Eigen::VectorXd q = joint_vector_from_assignments(model, parse_joint_assignments(p.get("joints")));
    warnings = enforce_joint_limits(model, p.flag_set("strict") ? LimitMode::kStrict : LimitMode::kClamp, &q);
    LinkPoses poses;
    forward_kinematics(model, q, &poses);
    camera = frontal_robot_camera();
    depth_mm = renderer.render_mm(camera, robot_mesh_instances(model, poses, Eigen::Isometry3d::Identity()));
    crop = crop_around_keypoints(depth_mm, project_keypoints_px(camera, robot_keypoints_world(model, poses)),
                                 config.robot_crop);
  } else {
    const std::string side_name = p.get("side");
    if (side_name != "right" && side_name != "left")
      throw Error(str("--side expects 'right' or 'left', found '", side_name, "'"));
    const HandSide side = side_name == "right" ? HandSide::kRight : HandSide::kLeft;
    const HumanHandModel model = HumanHandModel::load(default_human_hand_path(side), side);
    HandPose pose = parse_human_pose(p.get("pose"), p.get_double("scale"));
    PosedHand posed;
    pose_human_hand(model, pose, &posed);
    camera = forearm_human_camera(pose.T_world_wrist, config.forearm_camera);
    depth_mm = renderer.render_mm(camera, {MeshInstance{&posed.mesh, Eigen::Isometry3f::Identity()}});
    if (config.sensor_noise_enabled && !p.flag_set("no-noise"))
      apply_sensor_noise(config.sensor_noise, camera.intrinsics, {0, 0},
                         static_cast<uint64_t>(p.get_int("seed")), &depth_mm);
    crop = crop_hand(depth_mm, config.human_crop);
  }
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());

  write_depth_png_mm((out / (hand + "_depth.png")).string(), depth_mm);
  write_png((out / (hand + "_view.png")).string(), false_colour_depth(depth_mm));
  if (!crop.found) throw Error(str("no ", hand, " hand to crop in the rendered frame: ", crop.failure,
                                   " (the full frame was written to ", (out / (hand + "_depth.png")).string(), ")"));
  write_depth_png_mm((out / (hand + "_crop_depth.png")).string(), crop_to_mm(crop));
  write_png((out / (hand + "_crop_view.png")).string(), false_colour_crop(crop.image));

  std::ostringstream js;
  js << "{\n  \"hand\": \"" << hand << "\",\n  \"out\": \"" << out.string() << "\",\n"
     << "  \"frame\": {\"width_px\": " << depth_mm.cols << ", \"height_px\": " << depth_mm.rows << "},\n"
     << "  \"crop_box\": " << json_box(crop) << ",\n"
     << "  \"depth_window_mm\": {\"centre\": " << crop.window.centre_mm
     << ", \"half_range\": " << crop.window.half_range_mm << "},\n"
     << "  \"hand_pixels\": " << crop.hand_pixels;
  if (!crop.keypoints_crop_px.empty()) {
    js << ",\n  \"keypoints_crop_px\": [";
    for (size_t k = 0; k < crop.keypoints_crop_px.size(); ++k)
      js << (k ? ", " : "") << "[" << crop.keypoints_crop_px[k].x() << ", " << crop.keypoints_crop_px[k].y() << "]";
    js << "]";
  }
  js << ",\n  \"warnings\": " << warnings.size() << "\n}\n";
  std::fputs(js.str().c_str(), stdout);
  return 0;
}

}  // namespace transteleop
