#include "nn/net/transteleop_net.h"

#include "nn/layers/tensor_ops.h"

namespace transteleop {

TransteleopConfig resolve_widths(const TransteleopConfig& in) {
  TransteleopConfig c = in;
  TT_CHECK(c.image_size > 0 && c.image_size % 16 == 0, "image size ", c.image_size,
           " must be a positive multiple of 16");
  TT_CHECK(c.base_channels > 0 && c.joints > 0 && c.residual_blocks >= 0, "bad Transteleop widths");
  const int m = c.image_size / 16, flat = 16 * c.base_channels * m * m;
  const bool paper = c.variant == TransteleopVariant::kPaper;
  if (c.pose_width == 0) c.pose_width = paper ? 8192 : 512;
  if (c.zr_width == 0) c.zr_width = paper ? flat : 512;
  if (c.joint_hidden.empty()) c.joint_hidden = paper ? std::vector<int>{8192, 128} : std::vector<int>{512, 128};
  TT_CHECK(c.pose_width > 0 && c.zr_width > 0, "bad Transteleop embedding widths");
  for (int h : c.joint_hidden) TT_CHECK(h > 0, "bad joint module width ", h);
  return c;
}

TransteleopNet::TransteleopNet(const TransteleopConfig& in) : config_(resolve_widths(in)) {
  const TransteleopConfig& c = config_;
  const int B = c.base_channels, top = 16 * B, m = c.image_size / 16, flat = top * m * m;
  if (c.use_stn) stn_ = std::make_unique<Stn>(c.image_size);
  const Activation lrelu = Activation::kLeakyReLU, relu = Activation::kReLU;
  auto conv = [](const ConvBlockOptions& o) { return std::make_unique<ConvBlock>(o); };
  auto linear = [](const LinearBlockOptions& o) { return std::make_unique<LinearBlock>(o); };
  enc_conv_.push_back(conv({.in = 1, .out = B, .kernel = 7, .reflect_pad = 3, .bias = false,
                            .batch_norm = true, .act = lrelu}));
  for (int ch = B; ch < top; ch *= 2)
    enc_conv_.push_back(conv({.in = ch, .out = ch * 2, .kernel = 3, .stride = 2, .pad = 1,
                              .bias = false, .batch_norm = true, .act = lrelu}));
  for (int i = 0; i < c.residual_blocks; ++i)
    enc_res_.push_back(std::make_unique<ResidualBlock>(
        ResidualBlockOptions{.channels = top, .dropout = c.dropout}));
  emb_pose_ = linear({.in = flat, .out = c.pose_width, .batch_norm = true, .act = lrelu});
  emb_r_ = linear({.in = c.pose_width, .out = c.zr_width, .batch_norm = true, .act = relu});
  int width = c.zr_width;
  for (int h : c.joint_hidden) {
    joint_.push_back(linear({.in = width, .out = h, .batch_norm = true, .act = relu}));
    width = h;
  }
  joint_.push_back(linear({.in = width, .out = c.joints}));
  if (!c.decoder) return;
  if (c.zr_width != flat)
    dec_fc_ = linear({.in = c.zr_width, .out = flat, .batch_norm = true, .act = relu});
  for (int ch = top; ch > B; ch /= 2)
    dec_up_.push_back(std::make_unique<DeconvBlock>(
        DeconvBlockOptions{.in = ch, .out = ch / 2, .kernel = 3, .stride = 2, .pad = 1,
                           .output_pad = 1, .bias = false, .batch_norm = true, .act = relu}));
  dec_out_ = conv({.in = B, .out = 1, .kernel = 7, .reflect_pad = 3, .act = Activation::kTanh});
}

void TransteleopNet::init(Rng* rng) {
  init_release_params(params(), rng);
  if (stn_ && config_.stn_identity_init) stn_->init_identity();
}

TransteleopNet::Outputs TransteleopNet::forward(ExecContext& ctx, const Tensor& image, Rng* rng) {
  TT_CHECK(image.rank() == 4 && image.dim(1) == 1 && image.dim(2) == config_.image_size &&
               image.dim(3) == config_.image_size,
           "Transteleop input ", image.shape(), " expected (N, 1, ", config_.image_size, ", ",
           config_.image_size, ")");
  const Tensor* x = stn_ ? &stn_->forward(ctx, image) : &image;
  for (auto& b : enc_conv_) x = &b->forward(ctx, *x);
  for (auto& b : enc_res_) x = &b->forward(ctx, *x, rng);
  enc_shape_ = x->shape();
  flatten_forward(*x, &flat_);
  const Tensor& z_pose = emb_pose_->forward(ctx, flat_);
  const Tensor& z_r = emb_r_->forward(ctx, z_pose);
  const Tensor* j = &z_r;
  for (auto& b : joint_) j = &b->forward(ctx, *j);
  if (!config_.decoder) return {nullptr, j};
  const Tensor& d = dec_fc_ ? dec_fc_->forward(ctx, z_r) : z_r;
  reshape_forward(d, enc_shape_, &dec_in_);
  const Tensor* y = &dec_in_;
  for (auto& b : dec_up_) y = &b->forward(ctx, *y);
  y = &dec_out_->forward(ctx, *y);
  return {y, j};
}

void TransteleopNet::backward(ExecContext& ctx, const Tensor& d_image, const Tensor& d_joints) {
  // Decoder: image gradient back to Z_R.
  if (config_.decoder) {
    dec_out_->backward(ctx, d_image, &g_tmp_);
    for (int i = int(dec_up_.size()) - 1; i >= 0; --i) {
      dec_up_[i]->backward(ctx, g_tmp_, &g_tmp2_);
      std::swap(g_tmp_, g_tmp2_);
    }
    if (dec_fc_) {
      flatten_forward(g_tmp_, &g_map_);
      dec_fc_->backward(ctx, g_map_, &g_zr_);
    } else {
      flatten_forward(g_tmp_, &g_zr_);
    }
  }
  // Joint head: its gradient adds to Z_R's (Z_R feeds both heads).
  g_tmp_.copy_from(d_joints);
  for (int i = int(joint_.size()) - 1; i >= 0; --i) {
    joint_[i]->backward(ctx, g_tmp_, &g_tmp2_);
    std::swap(g_tmp_, g_tmp2_);
  }
  if (config_.decoder)
    accumulate(ctx, g_tmp_, &g_zr_);
  else
    g_zr_.copy_from(g_tmp_);
  emb_r_->backward(ctx, g_zr_, &g_tmp_);
  emb_pose_->backward(ctx, g_tmp_, &g_flat_);
  reshape_forward(g_flat_, enc_shape_, &g_enc_a_);
  for (int i = int(enc_res_.size()) - 1; i >= 0; --i) {
    enc_res_[i]->backward(ctx, g_enc_a_, &g_enc_b_);
    std::swap(g_enc_a_, g_enc_b_);
  }
  for (int i = int(enc_conv_.size()) - 1; i >= 0; --i) {
    const bool need_dx = i > 0 || stn_;
    enc_conv_[i]->backward(ctx, g_enc_a_, need_dx ? &g_enc_b_ : nullptr);
    std::swap(g_enc_a_, g_enc_b_);
  }
  if (stn_) stn_->backward(ctx, g_enc_a_);
}

// Each part's list (get(part)) under the part's name, in the order of the network.
template <typename Get>
std::vector<ParamRef> TransteleopNet::collect(Get get) {
  std::vector<ParamRef> p;
  auto add = [&](const std::string& name, auto& part) { append_params(name, get(part), &p); };
  if (stn_) add("stn.", *stn_);
  for (size_t i = 0; i < enc_conv_.size(); ++i)
    add("enc.conv" + std::to_string(i) + ".", *enc_conv_[i]);
  for (size_t i = 0; i < enc_res_.size(); ++i)
    add("enc.res" + std::to_string(i) + ".", *enc_res_[i]);
  add("emb.pose.", *emb_pose_);
  add("emb.r.", *emb_r_);
  for (size_t i = 0; i < joint_.size(); ++i) add("joint.fc" + std::to_string(i) + ".", *joint_[i]);
  if (dec_fc_) add("dec.fc.", *dec_fc_);
  for (size_t i = 0; i < dec_up_.size(); ++i) add("dec.up" + std::to_string(i) + ".", *dec_up_[i]);
  if (dec_out_) add("dec.out.", *dec_out_);
  return p;
}

std::vector<ParamRef> TransteleopNet::params() {
  return collect([](auto& part) { return part.params(); });
}
std::vector<ParamRef> TransteleopNet::buffers() {
  return collect([](auto& part) { return part.buffers(); });
}

int64_t TransteleopNet::num_params() {
  int64_t n = 0;
  for (auto& p : params()) n += p.value->size();
  return n;
}

}  // namespace transteleop
