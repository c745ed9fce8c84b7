// The Transteleop generator (REFERENCE.md §1): optional STN, encoder, embedding, joint module
// and decoder, in the compact (ours) or the paper (release) variant.
//   image (N, 1, 96, 96) -> [STN] -> encoder -> (N, 512, 6, 6) -> flatten 18432
//   compact: FC 512 BN LReLU = Z_pose -> FC 512 BN ReLU = Z_R
//            joints: Z_R -> 512 BN ReLU -> 128 BN ReLU -> 22;  decoder: Z_R -> FC 18432 BN ReLU
//   paper:   FC 8192 BN LReLU = Z_pose -> FC 18432 BN ReLU = Z_R
//            joints: Z_R -> 8192 BN ReLU -> 128 BN ReLU -> 22;  decoder: Z_R directly
//   decoder: reshape (512, 6, 6), 4 x [Deconv3 s2 p1 op1 BN ReLU], Pad3 Conv7 32->1 (bias) Tanh.
// forward() returns the robot image (N, 1, 96, 96) and the joints (N, 22); backward() takes
// their gradients and accumulates every parameter's gradient.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "train/exec_context.h"
#include "train/model/blocks.h"
#include "train/model/stn.h"
#include "train/param.h"
#include "train/rng.h"

namespace transteleop {

enum class TransteleopVariant { kCompact, kPaper };

struct TransteleopConfig {
  TransteleopVariant variant = TransteleopVariant::kCompact;
  bool use_stn = true;
  int image_size = 96;
  int joints = 22;
  int residual_blocks = 3;
  double dropout = 0.5;
  bool stn_identity_init = true;
};

class TransteleopNet {
 public:
  explicit TransteleopNet(const TransteleopConfig& config);

  // REFERENCE.md §1 init: conv/linear weights N(0, 0.02), biases 0, BN gamma N(1, 0.02).
  void init(Rng* rng);

  struct Outputs {
    const Tensor* image;   // (N, 1, S, S) in [-1, 1]
    const Tensor* joints;  // (N, J)
  };
  Outputs forward(ExecContext& ctx, const Tensor& image, Rng* rng);
  void backward(ExecContext& ctx, const Tensor& d_image, const Tensor& d_joints);

  std::vector<ParamRef> params();   // names as in the PyTorch reference (stn.loc1.weight, ...)
  std::vector<ParamRef> buffers();  // BN running statistics
  int64_t num_params();
  const TransteleopConfig& config() const { return config_; }

 private:
  TransteleopConfig config_;
  std::unique_ptr<Stn> stn_;
  std::vector<std::unique_ptr<ConvBlock>> enc_conv_;  // stem + 4 downsampling
  std::vector<std::unique_ptr<ResidualBlock>> enc_res_;
  std::unique_ptr<LinearBlock> emb_pose_, emb_r_;
  std::vector<std::unique_ptr<LinearBlock>> joint_;
  std::unique_ptr<LinearBlock> dec_fc_;  // compact only
  std::vector<std::unique_ptr<DeconvBlock>> dec_up_;
  std::unique_ptr<ConvBlock> dec_out_;

  Tensor flat_, dec_in_, g_zr_, g_tmp_, g_tmp2_, g_map_, g_flat_, g_enc_a_, g_enc_b_;
  Shape enc_shape_;
};

}  // namespace transteleop
