#include "train/model/teachnet_model.h"

#include "train/losses/joint_limit_loss.h"
#include "train/losses/mse_loss.h"
#include "train/model/train_step.h"

namespace transteleop {

namespace {
TeachNetConfig with_joints(TeachNetConfig c, int joints) {
  c.joints = joints;
  return c;
}
}  // namespace

TeachNetModel::TeachNetModel(const ModelConfig& config)
    : ModelBase(config),
      human_(with_joints(config.teachnet, 22)),
      robot_(with_joints(config.teachnet, 22)) {
  std::vector<ParamRef> params;
  append_params("human.", human_.params(), &params);
  append_params("robot.", robot_.params(), &params);
  add_optimizer(config.optimizer, std::move(params));
}

void TeachNetModel::init(Rng* rng) { init_release_params(params(), rng); }

std::vector<ParamRef> TeachNetModel::buffers() {
  std::vector<ParamRef> b;
  append_params("human.", human_.buffers(), &b);
  append_params("robot.", robot_.buffers(), &b);
  return b;
}

// The joint terms of one branch: MSE on the output convention plus the limit hinge on the
// angles; writes dL/dout (weighted) and returns {mse, hinge}.
static std::pair<double, double> joint_terms(const JointOutputMap& map, const LossConfig& w,
                                             double mse_weight, const Tensor& out,
                                             const Tensor& target, Tensor* theta, Tensor* d_theta,
                                             Tensor* d_out) {
  const double mse = mse_loss(out, target, d_out);
  scale(d_out, mse_weight);
  map.to_radians(out, theta);
  const double hinge = joint_limit_loss(*theta, map.lower_rad, map.upper_rad, d_theta);
  map.theta_grad_to_output(d_theta);  // dL/dout = dL/dtheta * dtheta/dout
  add_scaled(*d_theta, w.joint_limit_weight, d_out);
  return {mse, hinge};
}

std::vector<LossTerm> TeachNetModel::train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                                const GradReducer& reduce) {
  (void)rng;  // no dropout in TeachNet
  const LossConfig& w = config_.loss;
  TrainStep step(ctx, reduce);
  return step.update(optimizer(0), [&] {
    joint_map_.to_output(batch.joints, &target_);
    // Robot branch: its joint terms only (the consistency target is stop_grad(e_r)).
    const auto r = robot_.forward(ctx, batch.robot);
    const auto [mse_r, hinge_r] = joint_terms(joint_map_, w, w.robot_weight, *r.joints, target_,
                                              &angles_, &d_angles_, &d_out_r_);
    robot_.backward(ctx, empty_, d_out_r_);
    // Human branch: joint terms + consistency MSE(e_h, e_r), gradient into e_h only.
    const auto h = human_.forward(ctx, batch.human);
    const double consistency = mse_loss(*h.embedding, *r.embedding, &d_emb_h_);
    scale(&d_emb_h_, w.consistency_weight);
    const auto [mse_h, hinge_h] = joint_terms(joint_map_, w, w.human_weight, *h.joints, target_,
                                              &angles_, &d_angles_, &d_out_h_);
    const double rad = joint_rad(*h.joints, batch);
    human_.backward(ctx, d_emb_h_, d_out_h_);
    const double total = w.robot_weight * mse_r + w.human_weight * mse_h +
                         w.consistency_weight * consistency +
                         w.joint_limit_weight * (hinge_r + hinge_h);
    return std::vector<LossTerm>{{"total", total},
                                 {"joint_robot", mse_r},
                                 {"joint_human", mse_h},
                                 {"consistency", consistency},
                                 {"joint_limit", hinge_r + hinge_h},
                                 {"joint_rad", rad}};
  });
}

const Tensor& TeachNetModel::predict_joints(ExecContext& ctx, const Batch& batch) {
  return radians(*human_.forward(ctx, batch.human).joints);
}

}  // namespace transteleop
