// GANteleop (docs/paper_facts.md §1 baselines): Transteleop's generator G plus the PatchGAN
// discriminator D (patch_discriminator.h), trained with pix2pix's alternating updates and two
// optimizers (Adam lr 2e-4 each, the release's settings).
//
// What D sees: the release's discriminator has one input channel, so it judges the robot image
// alone (real I_R against generated G(x)); `discriminator.conditional: true` gives conditional
// pix2pix instead, D on (human x, robot image) stacked as 2 channels. Per step, with BCE the
// mean binary cross-entropy on the logit map (bce_with_logits_loss.h):
//   1. G forward: Ihat, joints = G(x)
//   2. D step:  L_D = w_d (BCE(D(I_R), 1) + BCE(D(stop_grad(Ihat)), 0))   (w_d = 0.5, pix2pix)
//               reduce(D params), D optimizer step
//   3. G step:  L_G = lambda_L1 L_recon(Ihat) + lambda_joint L_joint + lambda_GAN BCE(D(Ihat), 1)
//               with the updated D (its parameters get no update from this term),
//               reduce(G params), G optimizer step
// lambda_L1 = 150 on the L1 reconstruction and lambda_GAN = 1 are the release's; lambda_joint
// 10 as Transteleop.
#pragma once

#include <string>
#include <vector>

#include "nn/net/patch_discriminator.h"
#include "nn/net/transteleop_net.h"
#include "train/model/model_base.h"

namespace transteleop {

class GanteleopModel : public ModelBase {
 public:
  explicit GanteleopModel(const ModelConfig& config);

  std::string kind() const override { return "ganteleop"; }
  void init(Rng* rng) override;
  // Terms: total (L_G), recon, joint, gan (BCE(D(Ihat), 1)), d_real, d_fake, joint_rad.
  std::vector<LossTerm> train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                   const GradReducer& reduce) override;
  const Tensor& predict_joints(ExecContext& ctx, const Batch& batch) override;
  std::vector<ParamRef> buffers() override;  // params() and optimizers(): gen.* then disc.*

 private:
  static constexpr int kGenerator = 0, kDiscriminator = 1;  // optimizer(i)

  // D's input for image y: y itself, or (human, y) stacked when conditional.
  const Tensor& d_input(const Tensor& human, const Tensor& y, Tensor* buf) const;

  TransteleopNet gen_;
  PatchDiscriminator disc_;
  Tensor real_in_, fake_in_;             // (N, Cin, 96, 96) D inputs when conditional
  Tensor ones_, zeros_, d_logits_;       // (N, 1, 22, 22)
  Tensor d_fake_in_, d_fake_, scratch_;  // gradients w.r.t. D's input and G's image
  Tensor target_out_, d_image_, d_joints_;
};

}  // namespace transteleop
