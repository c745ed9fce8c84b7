// The Transteleop generator (docs/paper_facts.md §1): optional STN, encoder, embedding, joint module
// and decoder, in the compact (ours) or the paper (release) variant, or any widths in between.
// With base width B (32) and image size S (96), M = S/16, F = 16B * M * M (18432):
//   image (N, 1, S, S) -> [STN] -> encoder: Pad3 Conv7 1->B, 4 x Conv3 s2 (B -> 16B),
//   R residual blocks at 16B -> (N, 16B, M, M) -> flatten F
//   -> FC P BN LReLU = Z_pose -> FC Z BN ReLU = Z_R
//   joints:  Z_R -> [FC h BN ReLU for h in joint_hidden] -> FC 22 (no activation)
//   decoder: Z_R -> (FC F BN ReLU unless Z = F) -> reshape (16B, M, M),
//            4 x [Deconv3 s2 p1 op1 BN ReLU] (16B -> B), Pad3 Conv7 B->1 (bias) Tanh.
// Presets: compact P = 512, Z = 512, joint_hidden {512, 128}; paper P = 8192, Z = F (the decoder
// reads Z_R directly), joint_hidden {8192, 128}. Without the decoder (Robotonly) the net is
// encoder + embedding + joint module.
// forward() returns the robot image (N, 1, S, S) and the joints (N, J); backward() takes
// their gradients and accumulates every parameter's gradient.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/rng.h"
#include "nn/exec_context.h"
#include "nn/net/blocks.h"
#include "nn/net/stn.h"
#include "nn/param.h"

namespace transteleop {

enum class TransteleopVariant { kCompact, kPaper };

// A width left at 0 (or an empty joint_hidden) takes the variant's preset value.
struct TransteleopConfig {
  TransteleopVariant variant = TransteleopVariant::kCompact;
  bool use_stn = true;
  int image_size = 96;
  int joints = 22;
  int base_channels = 32;  // B: the stem's width; the encoder ends at 16B
  int residual_blocks = 3;
  double dropout = 0.5;
  bool stn_identity_init = true;
  int pose_width = 0;             // P, Z_pose: compact 512, paper 8192
  int zr_width = 0;               // Z, Z_R: compact 512, paper F (the encoder's flat size)
  std::vector<int> joint_hidden;  // compact {512, 128}, paper {8192, 128}
  bool decoder = true;            // false: no image output (Robotonly)
};

// The config with every preset width filled in (zr_width = F spelled out); checks the widths.
TransteleopConfig resolve_widths(const TransteleopConfig& config);

class TransteleopNet {
 public:
  explicit TransteleopNet(const TransteleopConfig& config);

  // docs/paper_facts.md §1 init: conv/linear weights N(0, 0.02), biases 0, BN gamma N(1, 0.02).
  void init(Rng* rng);

  struct Outputs {
    const Tensor* image;   // (N, 1, S, S) in [-1, 1]
    const Tensor* joints;  // (N, J)
  };
  // image is null without the decoder.
  Outputs forward(ExecContext& ctx, const Tensor& image, Rng* rng);
  // d_image is ignored without the decoder.
  void backward(ExecContext& ctx, const Tensor& d_image, const Tensor& d_joints);

  std::vector<ParamRef> params();   // names as in the PyTorch reference (stn.loc1.weight, ...)
  std::vector<ParamRef> buffers();  // BN running statistics
  int64_t num_params();
  const TransteleopConfig& config() const { return config_; }  // widths resolved
  // The STN-warped input of the last forward (N, 1, S, S), or null without the STN.
  const Tensor* warped_input() const { return stn_ ? &stn_->output() : nullptr; }

 private:
  template <typename Get>
  std::vector<ParamRef> collect(Get get);

  TransteleopConfig config_;
  std::unique_ptr<Stn> stn_;
  std::vector<std::unique_ptr<ConvBlock>> enc_conv_;  // stem + 4 downsampling
  std::vector<std::unique_ptr<ResidualBlock>> enc_res_;
  std::unique_ptr<LinearBlock> emb_pose_, emb_r_;
  std::vector<std::unique_ptr<LinearBlock>> joint_;
  std::unique_ptr<LinearBlock> dec_fc_;  // when Z != F (compact)
  std::vector<std::unique_ptr<DeconvBlock>> dec_up_;
  std::unique_ptr<ConvBlock> dec_out_;

  Tensor flat_, dec_in_, g_zr_, g_tmp_, g_tmp2_, g_map_, g_flat_, g_enc_a_, g_enc_b_;
  Shape enc_shape_;
};

}  // namespace transteleop
