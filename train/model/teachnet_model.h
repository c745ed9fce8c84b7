// TeachNet (docs/paper_facts.md §1 baselines) as the training loop sees it: two unshared branches
// (teachnet_branch.h), the robot branch on batch.robot and the human branch on batch.human,
// one optimizer over both. With theta_b = map(out_b) (joint_output.h; radians by default, as the
// release) and targets t in the same convention:
//   L = w_r MSE(out_r, t) + w_h MSE(out_h, t) + w_c MSE(e_h, stop_grad(e_r))
//       + w_l (hinge(theta_r) + hinge(theta_h))
// hinge(theta) = (1/N) sum_n sum_j max(0, lower_j - theta_nj) + max(0, theta_nj - upper_j) with
// the release limits (joint_limit_loss.h). The consistency term pulls the human embedding
// towards the robot one; stop_grad: no gradient of it reaches the robot branch.
// predict_joints uses the human branch (the teleoperation path).
#pragma once

#include <string>
#include <vector>

#include "nn/net/teachnet_branch.h"
#include "train/model/model_base.h"

namespace transteleop {

class TeachNetModel : public ModelBase {
 public:
  explicit TeachNetModel(const ModelConfig& config);

  std::string kind() const override { return "teachnet"; }
  void init(Rng* rng) override;
  // Terms: total, joint_robot, joint_human, consistency, joint_limit, joint_rad (human, rad^2).
  std::vector<LossTerm> train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                   const GradReducer& reduce) override;
  const Tensor& predict_joints(ExecContext& ctx, const Batch& batch) override;
  std::vector<ParamRef> buffers() override;

 private:
  TeachNetBranch human_, robot_;
  // (N, 22): targets, joint gradients, angles and their hinge gradients; (N, E): embeddings
  Tensor target_, d_out_h_, d_out_r_, angles_, d_angles_, d_emb_h_, empty_;
};

}  // namespace transteleop
