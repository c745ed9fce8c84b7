#include "train/model/transteleop_model.h"

#include "train/model/train_step.h"

namespace transteleop {

TransteleopModel::TransteleopModel(const ModelConfig& config)
    : ModelBase(config), net_(config.net) {
  TT_CHECK(config.net.decoder, "Transteleop needs its decoder");
  TT_CHECK(net_.config().joints == joint_map_.joints(), "joint count ", net_.config().joints);
  add_optimizer(config.optimizer, net_.params());
}

std::vector<LossTerm> TransteleopModel::train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                                   const GradReducer& reduce) {
  TrainStep step(ctx, reduce);
  return step.update(optimizer(0), [&] {
    const auto out = net_.forward(ctx, batch.human, rng);
    joint_map_.to_output(batch.joints, &target_out_);
    const HandLoss l = hand_loss(hand_loss_weights(), *out.image, *out.joints, batch.robot,
                                 batch.alpha, target_out_, &d_image_, &d_joints_);
    const double rad = joint_rad(*out.joints, batch);
    net_.backward(ctx, d_image_, d_joints_);
    return std::vector<LossTerm>{
        {"total", l.total}, {"recon", l.recon}, {"joint", l.joint}, {"joint_rad", rad}};
  });
}

const Tensor& TransteleopModel::predict_joints(ExecContext& ctx, const Batch& batch) {
  return predict_radians(ctx, net_, batch.human);
}

}  // namespace transteleop
