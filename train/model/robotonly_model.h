// Robotonly (docs/paper_facts.md §1 baselines): Transteleop's encoder, embedding and joint module
// fed the robot image (one fixed frontal view) instead of the human one; no decoder.
//   robot (N, 1, 96, 96) -> [STN] -> encoder -> Z_pose -> Z_R -> joint output (N, 22)
//   L = lambda_joint * MSE(out, target), target in the joint_output convention (joint_output.h).
// The upper bound of the comparison: the network sees the robot hand whose joints it predicts.
#pragma once

#include <string>
#include <vector>

#include "nn/net/transteleop_net.h"
#include "train/model/model_base.h"

namespace transteleop {

class RobotonlyModel : public ModelBase {
 public:
  explicit RobotonlyModel(const ModelConfig& config);

  std::string kind() const override { return "robotonly"; }
  void init(Rng* rng) override { net_.init(rng); }
  // Terms: total, joint (MSE in the output convention), joint_rad (MSE in rad^2).
  std::vector<LossTerm> train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                   const GradReducer& reduce) override;
  // Reads batch.robot.
  const Tensor& predict_joints(ExecContext& ctx, const Batch& batch) override;
  std::vector<ParamRef> buffers() override { return net_.buffers(); }

 private:
  TransteleopNet net_;
  Tensor target_out_, d_joints_, no_image_;  // (N, 22) each; no_image_ stays empty
};

}  // namespace transteleop
