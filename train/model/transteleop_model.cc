#include "train/model/transteleop_model.h"

#include "train/losses/transteleop_loss.h"
#include "train/model/release_joint_map.h"
#include "train/model/train_step.h"

namespace transteleop {

TransteleopModel::TransteleopModel(const ModelConfig& config)
    : config_(config), net_(config.net), joint_map_(release_joint_map(config.joint_output)) {
  TT_CHECK(config.net.decoder, "Transteleop needs its decoder");
  TT_CHECK(net_.config().joints == joint_map_.joints(), "joint count ", net_.config().joints);
  params_ = net_.params();
  optimizer_ = config.optimizer.make(params_);
}

std::vector<LossTerm> TransteleopModel::train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                                   const GradReducer& reduce) {
  TrainStep step(ctx, reduce);
  return step.update(*optimizer_, [&] {
    const auto out = net_.forward(ctx, batch.human, rng);
    joint_map_.to_output(batch.joints, &target_out_);
    HandLossWeights w;
    w.recon = config_.loss.recon_weight;
    w.joint = config_.loss.joint_weight;
    w.norm = config_.loss.recon_norm;
    const HandLoss l = hand_loss(w, *out.image, *out.joints, batch.robot, batch.alpha, target_out_,
                                 &d_image_, &d_joints_);
    // The error in rad as well (a metric: no gradient).
    joint_map_.to_radians(*out.joints, &theta_);
    const double joint_rad = mse_loss<float>(theta_, batch.joints, nullptr);
    net_.backward(ctx, d_image_, d_joints_);
    return std::vector<LossTerm>{
        {"total", l.total}, {"recon", l.recon}, {"joint", l.joint}, {"joint_rad", joint_rad}};
  });
}

const Tensor& TransteleopModel::predict_joints(ExecContext& ctx, const Batch& batch) {
  Rng unused(0);  // dropout draws only in training mode
  joint_map_.to_radians(*net_.forward(ctx, batch.human, &unused).joints, &theta_);
  return theta_;
}

}  // namespace transteleop
