#include "dataset/bighand_import.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "dataset/retarget_seeds.h"
#include "dataset/robot_view.h"
#include "render/depth_png.h"
#include "render/human_hand_model.h"
#include "render/render_config.h"

namespace transteleop {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

std::vector<BigHandFrame> read_bighand_labels(const std::string& path) {
  std::istringstream in(read_text_file(path, "label file"));
  std::vector<BigHandFrame> frames;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();  // CRLF files
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    std::vector<std::string> tokens{std::istream_iterator<std::string>(fields),
                                    std::istream_iterator<std::string>()};
    const size_t expected = 1 + 3 * kPairNumHumanKeypoints;
    if (tokens.size() != expected)
      throw Error(str("label file '", path, "', line ", line_number, ": ", tokens.size(),
                      " fields, expected ", expected, " (a frame name and 21 keypoints x, y, z "
                      "in mm, BigHand order)"));
    BigHandFrame frame;
    frame.name = tokens[0];
    if (frame.name.size() >= size_t(kPairFrameNameBytes))
      throw Error(str("label file '", path, "', line ", line_number, ": frame name '", frame.name,
                      "' is longer than ", kPairFrameNameBytes - 1, " bytes"));
    for (int k = 0; k < kPairNumHumanKeypoints; ++k) {
      for (int c = 0; c < 3; ++c) {
        const std::string& token = tokens[size_t(1 + 3 * k + c)];
        char* end = nullptr;
        const double value = std::strtod(token.c_str(), &end);
        if (end == token.c_str() || *end != '\0' || !std::isfinite(value))
          throw Error(str("label file '", path, "', line ", line_number, ": keypoint ",
                          bighand_keypoint_name(static_cast<BigHandKeypoint>(k)), " coordinate ",
                          "xyz"[c], " is '", token, "', expected a finite number (mm)"));
        frame.keypoints_mm[k][c] = value;
      }
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

void write_bighand_labels(const std::string& path, const std::vector<BigHandFrame>& frames) {
  std::FILE* out = std::fopen(path.c_str(), "w");
  if (out == nullptr) throw Error(str("cannot write the label file '", path, "'"));
  for (const BigHandFrame& frame : frames) {
    std::fprintf(out, "%s", frame.name.c_str());
    for (const Eigen::Vector3d& p : frame.keypoints_mm)
      std::fprintf(out, "\t%.3f\t%.3f\t%.3f", p.x(), p.y(), p.z());
    std::fprintf(out, "\n");
  }
  if (std::fclose(out) != 0) throw Error(str("writing the label file '", path, "' failed"));
}

BigHandImportConfig parse_bighand_import_config(const std::string& yaml_text,
                                                const std::string& origin,
                                                const std::string& base_dir) {
  BigHandImportConfig config;
  config.yaml_text = yaml_text;
  config.origin = origin;
  config.base_dir = base_dir;
  ConfigReader root = ConfigReader::parse(yaml_text, origin);
  config.frames_per_shard =
      root.get_at_least<int64_t>("frames_per_shard", config.frames_per_shard, 1);
  config.split = read_split_spec(root.section("split"));
  config.deflate_level = root.get_in_range<int>("deflate_level", config.deflate_level, 0, 9);

  ConfigReader camera = root.section("camera");
  CameraIntrinsics& k = config.camera;
  k.fx_px = camera.get("fx_px", k.fx_px);
  k.fy_px = camera.get("fy_px", k.fy_px);
  k.cx_px = camera.get("cx_px", k.cx_px);
  k.cy_px = camera.get("cy_px", k.cy_px);
  k.width_px = camera.get("width_px", k.width_px);
  k.height_px = camera.get("height_px", k.height_px);
  camera.finish();
  validate_intrinsics(k, camera.where());

  read_robot_section(root.section("robot"), base_dir, &config);
  ConfigReader human = root.section("human");
  config.human_mesh_path = resolve_config_path(base_dir, human.get<std::string>("mesh", ""));
  human.finish();
  config.retarget = read_retarget_options(root.section("retarget"));
  config.human_crop = read_hand_crop_options(root.section("human_crop"));
  config.robot_crop = read_keypoint_crop_options(root.section("robot_crop"));
  if (config.human_crop.output_size_px != kPairCropSizePx ||
      config.robot_crop.output_size_px != kPairCropSizePx)
    throw Error(str(root.where(), ": human_crop and robot_crop output_size_px must be ",
                    kPairCropSizePx, " (the shard format's crop size)"));
  root.finish();
  return config;
}

BigHandImportConfig load_bighand_import_config(const std::string& path) {
  const std::string base = fs::path(path).parent_path().string();
  return parse_bighand_import_config(read_text_file(path, "config"), path, base.empty() ? "." : base);
}

BigHandImportPlan plan_bighand_import(const BigHandImportConfig& config,
                                      const std::string& labels_path) {
  BigHandImportPlan plan;
  plan.frames = read_bighand_labels(labels_path);
  if (plan.frames.empty())
    throw Error(str("label file '", labels_path, "' holds no frame"));
  const int64_t n = int64_t(plan.frames.size());
  plan.num_shards = (n + config.frames_per_shard - 1) / config.frames_per_shard;
  resolve_split(config.split, plan.num_shards, plan.split_ranges);
  return plan;
}

namespace {

// Shared by the import's worker threads.
struct ImportShared {
  BigHandImportConfig config;
  std::string depth_dir;
  std::vector<BigHandFrame> frames;
  std::shared_ptr<RobotPairModels> robot;
};

DepthRendererOptions robot_renderer_options(const BigHandImportConfig& config) {
  DepthRendererOptions options;
  options.cull_back_faces = config.robot_cull_back_faces;
  return options;
}

class BigHandPairMaker : public PairMaker {
 public:
  explicit BigHandPairMaker(std::shared_ptr<const ImportShared> shared)
      : shared_(std::move(shared)),
        renderer_(robot_renderer_options(shared_->config)),
        robot_view_(shared_->robot, &renderer_) {}

  SlotOutcome make(int64_t shard, int64_t index, Pair* pair) override {
    const ImportShared& s = *shared_;
    const size_t f = size_t(shard * s.config.frames_per_shard + index);
    const BigHandFrame& frame = s.frames[f];
    SlotOutcome outcome;

    Clock::time_point t = Clock::now();
    const std::string png = (fs::path(s.depth_dir) / frame.name).string();
    const cv::Mat1f depth_mm = read_depth_png_mm(png);
    if (depth_mm.cols != s.config.camera.width_px || depth_mm.rows != s.config.camera.height_px)
      throw Error(str("depth image '", png, "' is ", depth_mm.cols, "x", depth_mm.rows,
                      ", the import config's camera is ", s.config.camera.width_px, "x",
                      s.config.camera.height_px));
    times_.add("read_png", seconds_since(t));

    t = Clock::now();
    crop_hand(depth_mm, {0, 0}, s.config.human_crop, &crop_, &scratch_);
    times_.add("human_crop", seconds_since(t));
    if (!crop_.found) {
      outcome.rejected.human_crop = 1;
      return outcome;
    }

    std::array<Eigen::Vector3d, kPairNumHumanKeypoints> keypoints_m;
    for (int k = 0; k < kPairNumHumanKeypoints; ++k) keypoints_m[k] = 1e-3 * frame.keypoints_mm[k];
    RobotViewStatus status = RobotViewStatus::kRetargetRejected;
    try {
      status = robot_view_.make(keypoints_m, pair, &times_);
    } catch (const Error&) {
      // Degenerate labels (coincident keypoints, a flat palm): the frame cannot be retargeted.
      status = RobotViewStatus::kRetargetRejected;
    }
    if (status == RobotViewStatus::kRetargetRejected) {
      outcome.rejected.retarget = 1;
      return outcome;
    }
    if (status == RobotViewStatus::kCropFailed) {
      outcome.rejected.robot_crop = 1;
      return outcome;
    }

    crop_.image.copyTo(pair->human_crop);
    for (int k = 0; k < kPairNumHumanKeypoints; ++k)
      pair->human_keypoints_camera_m[k] = keypoints_m[k].cast<float>();
    pair->hand_angles_rad.fill(std::numeric_limits<double>::quiet_NaN());
    pair->hand_scale = std::numeric_limits<double>::quiet_NaN();
    pair->T_world_wrist = Eigen::Isometry3d::Identity();
    pair->T_world_human_camera = Eigen::Isometry3d::Identity();
    pair->seed = uint64_t(f);
    pair->attempts = 1;
    pair->origin = PairOrigin::kRecording;
    pair->frame_name = frame.name;
    outcome.accepted = true;
    return outcome;
  }
  StageTimes stage_times() const override { return times_; }

 private:
  std::shared_ptr<const ImportShared> shared_;
  DepthRenderer renderer_;  // draws only the robot
  RobotViewMaker robot_view_;
  CropResult crop_;
  CropScratch scratch_;
  StageTimes times_;
};

}  // namespace

RunReport import_bighand(const BigHandImportConfig& config, const std::string& labels_path,
                         const std::string& depth_dir, const std::string& out_dir,
                         const RunOptions& options) {
  BigHandImportPlan plan = plan_bighand_import(config, labels_path);
  auto shared = std::make_shared<ImportShared>();
  shared->config = config;
  shared->depth_dir = depth_dir;
  shared->frames = std::move(plan.frames);
  shared->robot = load_robot_pair_models(config.robot_model, config.package_paths, config.mapping_path,
                                         config.retarget, config.robot_crop, config.robot_render);
  validate_hand_crop(config.human_crop);
  const HandSide side = shared->robot->mapping.human_side;
  const HumanHandModel human = HumanHandModel::load(
      config.human_mesh_path.empty() ? default_human_hand_path(side) : config.human_mesh_path, side);
  {
    Retargeter retargeter(shared->robot->robot, shared->robot->mapping, config.retarget);
    shared->robot->retarget_seeds = prototype_seed_configurations(&retargeter, human);
  }

  // What the shards record as their config: the import config and the label file it was run on.
  const std::string labels_text = read_text_file(labels_path, "label file");
  const uint32_t labels_crc = crc32_update(
      0, reinterpret_cast<const uint8_t*>(labels_text.data()), labels_text.size());
  char source[160];
  std::snprintf(source, sizeof(source), "\n# import: labels %s, %zu frames, crc32 0x%08x",
                fs::path(labels_path).filename().string().c_str(), shared->frames.size(),
                labels_crc);

  ShardPlan shard_plan;
  shard_plan.num_shards = plan.num_shards;
  ShardRange ranges[3];
  for (int s = 0; s < 3; ++s) ranges[s] = plan.split_ranges[s];
  shard_plan.split = [r0 = ranges[0], r1 = ranges[1]](int64_t k) {
    return std::string(k < r0.end ? kSplitNames[0] : k < r1.end ? kSplitNames[1] : kSplitNames[2]);
  };
  const int64_t frames = int64_t(shared->frames.size()), per_shard = config.frames_per_shard;
  shard_plan.capacity = [frames, per_shard](int64_t k) {
    return std::min(per_shard, frames - k * per_shard);
  };
  shard_plan.origin = pair_origin_name(PairOrigin::kRecording);
  shard_plan.generator_config =
      config.yaml_text + source + input_files_record(config.mapping_path, config.robot_model, config.human_mesh_path);
  shard_plan.legacy_generator_config = config.yaml_text + source + "\n";
  shard_plan.write.deflate_level = config.deflate_level;
  RunOptions run_options = options;
  run_options.label = "import";
  return run_shards(shard_plan,
                    [shared]() -> std::unique_ptr<PairMaker> {
                      return std::make_unique<BigHandPairMaker>(shared);
                    },
                    out_dir, run_options);
}

}  // namespace transteleop
