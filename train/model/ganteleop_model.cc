#include "train/model/ganteleop_model.h"

#include "nn/layers/tensor_ops.h"
#include "train/losses/bce_with_logits_loss.h"
#include "train/model/train_step.h"

namespace transteleop {

GanteleopModel::GanteleopModel(const ModelConfig& config)
    : ModelBase(config),
      gen_(config.net),
      disc_(config.discriminator, config.discriminator.conditional ? 2 : 1) {
  TT_CHECK(config.net.decoder, "GANteleop's generator needs its decoder");
  // Prefixed as in params(), so the two optimizers' state names are distinct.
  std::vector<ParamRef> g_params, d_params;
  append_params("gen.", gen_.params(), &g_params);
  append_params("disc.", disc_.params(), &d_params);
  add_optimizer(config.optimizer, std::move(g_params));                // kGenerator
  add_optimizer(config.discriminator_optimizer, std::move(d_params));  // kDiscriminator
}

void GanteleopModel::init(Rng* rng) {
  gen_.init(rng);
  init_release_params(optimizer(kDiscriminator).params(), rng);
}

std::vector<ParamRef> GanteleopModel::buffers() {
  std::vector<ParamRef> p;
  append_params("gen.", gen_.buffers(), &p);
  append_params("disc.", disc_.buffers(), &p);
  return p;
}

const Tensor& GanteleopModel::d_input(const Tensor& human, const Tensor& y, Tensor* buf) const {
  if (!config_.discriminator.conditional) return y;
  concat_forward(human, y, buf);
  return *buf;
}

std::vector<LossTerm> GanteleopModel::train_step(ExecContext& ctx, const Batch& batch, Rng* rng,
                                                 const GradReducer& reduce) {
  const LossConfig& w = config_.loss;
  TrainStep step(ctx, reduce);
  // 1. Generator forward.
  const auto out = gen_.forward(ctx, batch.human, rng);
  const Tensor& fake = *out.image;

  // 2. Discriminator step on real and (detached) generated images.
  const auto [d_real, d_fake] = step.update(optimizer(kDiscriminator), [&] {
    const Tensor& real_logits = disc_.forward(ctx, d_input(batch.human, batch.robot, &real_in_));
    ones_.resize(real_logits.shape());
    ones_.fill(1.f);
    zeros_.resize_zero(real_logits.shape());
    const double real = bce_with_logits_loss(real_logits, ones_, &d_logits_);
    scale(&d_logits_, w.discriminator_weight);
    disc_.backward(ctx, d_logits_, nullptr);
    const double generated = bce_with_logits_loss(
        disc_.forward(ctx, d_input(batch.human, fake, &fake_in_)), zeros_, &d_logits_);
    scale(&d_logits_, w.discriminator_weight);
    disc_.backward(ctx, d_logits_, nullptr);  // stop_grad: nothing flows into G
    return std::pair{real, generated};
  });

  // 3. Generator step: hand loss + adversarial loss through the updated D.
  return step.update(optimizer(kGenerator), [&] {
    const double gan = bce_with_logits_loss(
        disc_.forward(ctx, d_input(batch.human, fake, &fake_in_)), ones_, &d_logits_);
    scale(&d_logits_, w.gan_weight);
    disc_.backward(ctx, d_logits_, &d_fake_in_);
    const Tensor* d_adv = &d_fake_in_;        // dL_G/dIhat of the adversarial term
    if (config_.discriminator.conditional) {  // keep the image channel's gradient
      concat_backward(d_fake_in_, batch.human.shape(), fake.shape(), &scratch_, &d_fake_);
      d_adv = &d_fake_;
    }
    joint_map_.to_output(batch.joints, &target_out_);
    const HandLoss l = hand_loss(hand_loss_weights(), fake, *out.joints, batch.robot, batch.alpha,
                                 target_out_, &d_image_, &d_joints_);
    accumulate(ctx, *d_adv, &d_image_);
    const double rad = joint_rad(*out.joints, batch);
    gen_.backward(ctx, d_image_, d_joints_);
    return std::vector<LossTerm>{{"total", l.total + w.gan_weight * gan},
                                 {"recon", l.recon},
                                 {"joint", l.joint},
                                 {"gan", gan},
                                 {"d_real", d_real},
                                 {"d_fake", d_fake},
                                 {"joint_rad", rad}};
  });
}

const Tensor& GanteleopModel::predict_joints(ExecContext& ctx, const Batch& batch) {
  return predict_radians(ctx, gen_, batch.human);
}

}  // namespace transteleop
