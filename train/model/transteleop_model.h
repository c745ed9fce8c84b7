// Transteleop as the training loop sees it (docs/paper_facts.md §1-2): the generator, L_hand and
// one optimizer (Adam by default). Transteleop without STN is this class with stn off.
//   forward human (N, 1, 96, 96) -> robot image Ihat (N, 1, 96, 96), joint output (N, 22)
//   L = lambda_recon * (1/M) sum alpha (I_R - Ihat)^2 + lambda_joint * MSE(out, target)
// with target the batch joints in the joint_output convention (joint_output.h: normalised to
// the release limits by default, so the MSE is on normalised values; predictions are in rad).
#pragma once

#include <string>
#include <vector>

#include "nn/net/transteleop_net.h"
#include "train/model/model_base.h"

namespace transteleop {

class TransteleopModel : public ModelBase {
 public:
  explicit TransteleopModel(const ModelConfig& config);

  std::string kind() const override { return "transteleop"; }
  void init(Rng* rng) override { net_.init(rng); }
  // Terms: total, recon, joint (MSE in the output convention), joint_rad (MSE in rad^2).
  std::vector<LossTerm> train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                   const GradReducer& reduce) override;
  const Tensor& predict_joints(ExecContext& ctx, const Batch& batch) override;
  std::vector<ParamRef> buffers() override { return net_.buffers(); }

  TransteleopNet& net() { return net_; }

 private:
  TransteleopNet net_;
  Tensor target_out_, d_image_, d_joints_;  // (N, 22), (N, 1, S, S), (N, 22)
};

}  // namespace transteleop
