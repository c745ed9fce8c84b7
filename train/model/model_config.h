// The model, loss and optimizer sections of a training YAML (configs/train/*.yaml), read
// strictly: every key of a section is named here, unknown keys are rejected naming the closest
// valid one, and a bad value names the file, the key, what was expected and what was found.
//
//   model:      kind (transteleop | robotonly | teachnet | ganteleop) and the structure
//   loss:       the loss weights of that kind
//   optimizer:  adam (lr, betas, eps, weight_decay) or sgd (lr, momentum, weight_decay), and the
//               step schedule lr(epoch) = lr * gamma^floor(epoch / step_epochs) the loop applies;
//               GANteleop's discriminator has its own `discriminator:` subsection
// Keys and defaults: configs/train/transteleop_compact.yaml documents every one.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "nn/net/joint_output.h"
#include "nn/net/patch_discriminator.h"
#include "nn/net/teachnet_branch.h"
#include "nn/net/transteleop_net.h"
#include "train/losses/reconstruction_loss.h"
#include "train/optim/adam.h"
#include "train/optim/sgd.h"
#include "train/optim/step_lr.h"

namespace transteleop {

class ConfigReader;
class Model;

enum class ModelKind { kTransteleop, kRobotonly, kTeachNet, kGanteleop };
const char* model_kind_name(ModelKind kind);  // "transteleop", ...

struct LossConfig {
  // Transteleop, Robotonly, GANteleop's generator: L = recon * L_recon + joint * L_joint.
  double recon_weight = 1;  // lambda_recon (GANteleop: lambda_L1, 150 in the release)
  double joint_weight = 10;  // lambda_joint
  ReconstructionNorm recon_norm = ReconstructionNorm::kL2;
  // GANteleop: + gan * BCE(D(G(x)), 1) for G; D minimises d * (BCE(D(real), 1) + BCE(D(fake), 0)).
  double gan_weight = 1;
  double discriminator_weight = 0.5;  // pix2pix halves D's loss
  // TeachNet: robot * MSE_r + human * MSE_h + consistency * MSE(e_h, sg(e_r)) + limit * hinges.
  double robot_weight = 1, human_weight = 1, consistency_weight = 1, joint_limit_weight = 1;
};

enum class OptimizerType { kAdam, kSgd };

struct OptimizerConfig {
  OptimizerType type = OptimizerType::kAdam;
  AdamOptions adam;  // lr 0.002, betas (0.5, 0.999), eps 1e-8 (docs/paper_facts.md §2)
  SgdOptions sgd;
  int step_epochs = 30;  // lr x gamma every step_epochs epochs
  double gamma = 0.1;

  double lr() const { return type == OptimizerType::kAdam ? adam.lr : sgd.lr; }
  StepLr schedule() const { return StepLr(lr(), step_epochs, gamma); }
  std::unique_ptr<Optimizer> make(std::vector<ParamRef> params) const;
};

struct ModelConfig {
  ModelKind kind = ModelKind::kTransteleop;
  TransteleopConfig net;  // Transteleop, Robotonly (decoder off) and GANteleop's generator
  TeachNetConfig teachnet;
  PatchDiscriminatorConfig discriminator;
  JointOutput joint_output = JointOutput::kNormalized;
  LossConfig loss;
  OptimizerConfig optimizer;                // the generator's (the only one but for GANteleop)
  OptimizerConfig discriminator_optimizer;  // GANteleop
};

// The defaults of `kind` (before the file's keys): the compact Transteleop structure, the
// release's loss weights and optimizers (GANteleop: lr 2e-4 for both networks, L1 recon x150;
// Robotonly: no STN).
ModelConfig default_model_config(ModelKind kind);

// Reads and finishes the sections model, loss and optimizer of root (the caller finishes root,
// which holds the loop's sections too). Throws Error on an unknown key or a bad value.
ModelConfig read_model_config(ConfigReader& root);

// The model a config describes (train/model/make_model.cc), parameters not yet initialised.
std::unique_ptr<Model> make_model(const ModelConfig& config);

}  // namespace transteleop
