#include "train/model/robotonly_model.h"

#include "train/losses/mse_loss.h"
#include "train/model/release_joint_map.h"
#include "train/model/train_step.h"

namespace transteleop {

namespace {
TransteleopConfig without_decoder(TransteleopConfig c) {
  c.decoder = false;
  return c;
}
}  // namespace

RobotonlyModel::RobotonlyModel(const ModelConfig& config)
    : config_(config),
      net_(without_decoder(config.net)),
      joint_map_(release_joint_map(config.joint_output)) {
  TT_CHECK(net_.config().joints == joint_map_.joints(), "joint count ", net_.config().joints);
  params_ = net_.params();
  optimizer_ = config.optimizer.make(params_);
}

std::vector<LossTerm> RobotonlyModel::train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                                 const GradReducer& reduce) {
  TrainStep step(ctx, reduce);
  return step.update(*optimizer_, [&] {
    const auto out = net_.forward(ctx, batch.robot, rng);
    joint_map_.to_output(batch.joints, &target_out_);
    const double joint = mse_loss(*out.joints, target_out_, &d_joints_);
    const float w = float(config_.loss.joint_weight);
    for (int64_t i = 0; i < d_joints_.size(); ++i) d_joints_[i] *= w;
    joint_map_.to_radians(*out.joints, &theta_);
    const double joint_rad = mse_loss<float>(theta_, batch.joints, nullptr);
    net_.backward(ctx, no_image_, d_joints_);
    return std::vector<LossTerm>{{"total", w * joint}, {"joint", joint}, {"joint_rad", joint_rad}};
  });
}

const Tensor& RobotonlyModel::predict_joints(ExecContext& ctx, const Batch& batch) {
  Rng unused(0);  // dropout draws only in training mode
  joint_map_.to_radians(*net_.forward(ctx, batch.robot, &unused).joints, &theta_);
  return theta_;
}

}  // namespace transteleop
