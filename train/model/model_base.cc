#include "train/model/model_base.h"

#include "train/losses/mse_loss.h"
#include "train/model/release_joint_map.h"

namespace transteleop {

ModelBase::ModelBase(const ModelConfig& config)
    : config_(config), joint_map_(release_joint_map(config.joint_output)) {}

std::vector<ParamRef> ModelBase::params() {
  std::vector<ParamRef> p;
  for (auto& o : optimizers_) p.insert(p.end(), o->params().begin(), o->params().end());
  return p;
}

std::vector<Optimizer*> ModelBase::optimizers() {
  std::vector<Optimizer*> o;
  for (auto& opt : optimizers_) o.push_back(opt.get());
  return o;
}

void ModelBase::add_optimizer(const OptimizerConfig& optimizer, std::vector<ParamRef> params) {
  optimizers_.push_back(optimizer.make(std::move(params)));
}

const Tensor& ModelBase::radians(const Tensor& out) {
  joint_map_.to_radians(out, &theta_);
  return theta_;
}

const Tensor& ModelBase::predict_radians(ExecContext& ctx, TransteleopNet& net,
                                         const Tensor& image) {
  // Dropout draws only in training mode; a fresh Rng keeps a training-mode call repeatable.
  Rng unused(0);
  const TransteleopNet::Outputs out = net.forward(ctx, image, &unused);
  last_images_ = {out.image, net.warped_input()};
  return radians(*out.joints);
}

double ModelBase::joint_rad(const Tensor& out, const Batch& batch) {
  return mse_loss<float>(radians(out), batch.joints, nullptr);
}

HandLossWeights ModelBase::hand_loss_weights() const {
  HandLossWeights w;
  w.recon = config_.loss.recon_weight;
  w.joint = config_.loss.joint_weight;
  w.norm = config_.loss.recon_norm;
  return w;
}

void scale(Tensor* g, double w) {
  for (int64_t i = 0; i < g->size(); ++i) (*g)[i] *= float(w);
}

void add_scaled(const Tensor& g, double w, Tensor* acc) {
  for (int64_t i = 0; i < g.size(); ++i) (*acc)[i] += float(w) * g[i];
}

}  // namespace transteleop
