#include "train/model/robotonly_model.h"

#include "train/losses/mse_loss.h"
#include "train/model/train_step.h"

namespace transteleop {

namespace {
TransteleopConfig without_decoder(TransteleopConfig c) {
  c.decoder = false;
  return c;
}
}  // namespace

RobotonlyModel::RobotonlyModel(const ModelConfig& config)
    : ModelBase(config), net_(without_decoder(config.net)) {
  TT_CHECK(net_.config().joints == joint_map_.joints(), "joint count ", net_.config().joints);
  add_optimizer(config.optimizer, net_.params());
}

std::vector<LossTerm> RobotonlyModel::train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                                 const GradReducer& reduce) {
  TrainStep step(ctx, reduce);
  return step.update(optimizer(0), [&] {
    const auto out = net_.forward(ctx, batch.robot, rng);
    joint_map_.to_output(batch.joints, &target_out_);
    const double joint = mse_loss(*out.joints, target_out_, &d_joints_);
    const float w = float(config_.loss.joint_weight);
    scale(&d_joints_, w);
    const double rad = joint_rad(*out.joints, batch);
    net_.backward(ctx, no_image_, d_joints_);
    return std::vector<LossTerm>{{"total", w * joint}, {"joint", joint}, {"joint_rad", rad}};
  });
}

const Tensor& RobotonlyModel::predict_joints(ExecContext& ctx, const Batch& batch) {
  return predict_radians(ctx, net_, batch.robot);
}

}  // namespace transteleop
