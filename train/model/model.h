// What the training loop sees of any model (Transteleop and its variants, Robotonly, TeachNet,
// GANteleop): a training step on a batch, joint predictions for evaluation, the parameters and
// buffers to checkpoint, and the optimizers (one per separately updated network) whose state a
// checkpoint must keep. Models are built from the YAML config (model_config.h).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/rng.h"
#include "nn/exec_context.h"
#include "nn/param.h"
#include "train/data/batch.h"
#include "train/optim/optimizer.h"

namespace transteleop {

// Called on a group of parameters right before the optimizer updates them: turns the local
// gradients into the global batch's gradients (an MPI allreduce; nothing in a single process).
using GradReducer = std::function<void(const std::vector<ParamRef>& params)>;

// One named scalar of a step (the total first), mean over the local batch.
struct LossTerm {
  std::string name;  // "total", "recon", "joint", "d_real", ...
  double value;
};

class Model {
 public:
  virtual ~Model() = default;
  virtual std::string kind() const = 0;  // "transteleop", "robotonly", "teachnet", "ganteleop"

  // docs/paper_facts.md §1 initialisation, drawn from rng.
  virtual void init(Rng* rng) = 0;

  // One optimisation step in training mode, the caller's mode restored at the end (the steps of
  // train_step.h): for each optimizer, zero its gradients, forward, losses, backward, then
  // reduce(its params) and its step. Returns the loss terms.
  virtual std::vector<LossTerm> train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                           const GradReducer& reduce) = 0;

  // Predicted joints (N, 22), rad, for the batch in the context's mode (the loop sets
  // ctx.training = false for validation). Reads batch.human, or batch.robot for Robotonly.
  virtual const Tensor& predict_joints(ExecContext& ctx, const Batch& batch) = 0;

  // The images of the last predict_joints call, each (N, 1, S, S) in [-1, 1], or null where the
  // model makes none: the generated robot image (no decoder: Robotonly, TeachNet) and the STN's
  // warped input (no STN). Valid until the model's next call.
  struct PredictedImages {
    const Tensor* generated = nullptr;
    const Tensor* warped_input = nullptr;
  };
  virtual PredictedImages last_images() const { return {}; }

  // Every parameter (unique names) and buffer (BN running statistics), in a fixed order.
  virtual std::vector<ParamRef> params() = 0;
  virtual std::vector<ParamRef> buffers() = 0;
  // The optimizers, in a fixed order (GANteleop: generator, discriminator).
  virtual std::vector<Optimizer*> optimizers() = 0;
};

}  // namespace transteleop
