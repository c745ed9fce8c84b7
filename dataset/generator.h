// The synthetic pair factory: config -> shards.
//
// One candidate pair from a seed s (every step a pure function of the config and s):
//   1. sample a hand (pose_sampler.h: sample_hand(config, s)): angles, wrist orientation relative
//      to the forearm, scale, jittered camera mount;
//   2. pose the human mesh (render/human_hand_skinning.h), add the forearm (render/forearm.h, at
//      the hand's scale, when human.forearm.enabled) and place the forearm camera (render/camera.h
//      forearm_human_camera); forearm and camera are fixed to the forearm frame = the human world;
//   3. render the human depth (render/depth_renderer.h) into the window of the sensor frame that
//      holds the projected mesh plus a 3-pixel margin (bit-identical to the same pixels of a
//      full-frame render; the rest of the frame is background, which the noise leaves alone and
//      the crop treats as background), add sensor noise (render/sensor_noise.h, seeded from s),
//      and crop the hand (render/hand_crop.h crop_hand, the same function that crops real frames);
//   4. retarget, render and crop the robot (robot_view.h);
//   5. the pair: both crops, joints, keypoints, pose parameters, camera poses, residuals, s.
// A candidate is rejected when no hand is found in the human frame, the retargeting's fingertip
// error exceeds retarget.reject_tip_error_mm, or the robot crop fails.
//
// Slots and seeds: slot i of shard k draws candidates a = 0, 1, ... with seeds
//   s_0 = derive_sample_seed(config.seed, k, i),   s_a = derive_sample_seed(s_0, a, 0) (a >= 1)
// until one is accepted (at most max_attempts; more is an Error: the config rejects nearly
// everything). Every shard thus holds exactly samples_per_shard pairs, and its rejected_*
// attributes count the rejected candidates.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "dataset/dataset_config.h"
#include "dataset/robot_view.h"
#include "dataset/shard_runner.h"
#include "render/depth_renderer.h"
#include "render/forearm.h"
#include "render/human_hand_model.h"
#include "render/human_hand_skinning.h"

namespace transteleop {

// Everything loaded once and shared read-only by the worker threads.
struct GeneratorModels {
  DatasetConfig config;
  std::shared_ptr<RobotPairModels> robot;  // with the prototype warm-start seeds
  std::shared_ptr<const HumanHandModel> human;
};
// Loads the robot, the mapping and the human hand, and computes the retargeting's prototype
// seeds (retarget_seeds.h; deterministic). Throws Error naming what cannot be loaded.
std::shared_ptr<const GeneratorModels> load_generator_models(const DatasetConfig& config);

// The seed of candidate `attempt` of slot (shard, index) (see above).
uint64_t candidate_seed(uint64_t config_seed, int64_t shard, int64_t index, int attempt);

enum class CandidateStatus { kAccepted, kHumanCropFailed, kRetargetRejected, kRobotCropFailed };

// One worker thread's pipeline (its own OSMesa renderer, Ceres problem, buffers).
class SyntheticPairMaker : public PairMaker {
 public:
  explicit SyntheticPairMaker(std::shared_ptr<const GeneratorModels> models);
  ~SyntheticPairMaker() override;

  SlotOutcome make(int64_t shard, int64_t index, Pair* pair) override;
  StageTimes stage_times() const override { return times_; }

  // Steps 1-5 for one seed (the candidate's attempt count is not set).
  CandidateStatus make_candidate(uint64_t seed, Pair* pair);

 private:
  std::shared_ptr<const GeneratorModels> models_;
  std::unique_ptr<DepthRenderer> renderer_;        // the human hand (culled if the config says so)
  std::unique_ptr<DepthRenderer> robot_renderer_;  // back faces culled if the config says so
  std::unique_ptr<RobotViewMaker> robot_view_;
  PosedHand posed_;
  TriangleMesh forearm_;  // the forearm at this candidate's hand scale (render/forearm.h)
  cv::Mat1f depth_mm_;
  CropResult crop_;
  CropScratch scratch_;
  StageTimes times_;
};

// The shard plan of a config (capacity = samples_per_shard, split by config.split_ranges).
ShardPlan synthetic_shard_plan(const DatasetConfig& config);

// Loads the models and runs the requested shards (shard_runner.h).
RunReport generate_dataset(const DatasetConfig& config, const std::string& out_dir,
                           const RunOptions& options);

}  // namespace transteleop
