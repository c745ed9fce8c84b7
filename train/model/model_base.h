// What the four models share behind the Model interface: their config, the release joint map
// between the networks' joint output and radians, their optimizers (one per separately trained
// network), and the pieces of their steps that are the same in each: the angles of a joint
// output, the joint_rad metric, the hand loss's weights, a weighted gradient. The step itself is
// train_step.h.
#pragma once

#include <memory>
#include <vector>

#include "nn/net/joint_output.h"
#include "nn/net/transteleop_net.h"
#include "train/losses/transteleop_loss.h"
#include "train/model/model.h"
#include "train/model/model_config.h"

namespace transteleop {

class ModelBase : public Model {
 public:
  // Every optimizer's parameters, in optimizer order (GANteleop: gen.*, then disc.*).
  std::vector<ParamRef> params() override;
  std::vector<Optimizer*> optimizers() override;
  // The images of the last predict_radians (TeachNet, which does not use it, has none).
  PredictedImages last_images() const override { return last_images_; }

 protected:
  explicit ModelBase(const ModelConfig& config);

  // Adds the next optimizer (in optimizers() order), made from `optimizer` over `params`.
  void add_optimizer(const OptimizerConfig& optimizer, std::vector<ParamRef> params);
  Optimizer& optimizer(int i) { return *optimizers_[size_t(i)]; }

  // theta_ = the joint output `out` (N, J) in rad; returns theta_.
  const Tensor& radians(const Tensor& out);
  // The joints of `net` for `image` (N, 1, S, S) in the context's mode, in rad (theta_).
  const Tensor& predict_radians(ExecContext& ctx, TransteleopNet& net, const Tensor& image);
  // The metric joint_rad: MSE in rad^2 between the joint output `out` in rad and batch.joints;
  // no gradient (the loss is on the output convention).
  double joint_rad(const Tensor& out, const Batch& batch);
  // L_hand's weights (Transteleop, GANteleop's generator) from the loss section.
  HandLossWeights hand_loss_weights() const;

  const ModelConfig config_;
  const JointOutputMap joint_map_;
  Tensor theta_;  // (N, J) rad
  PredictedImages last_images_;

 private:
  std::vector<std::unique_ptr<Optimizer>> optimizers_;
};

// A weighted loss term's gradient: d(w L)/dx = w dL/dx, multiplied in float as the layers'.
void scale(Tensor* g, double w);                          // g *= w
void add_scaled(const Tensor& g, double w, Tensor* acc);  // acc += w * g

}  // namespace transteleop
