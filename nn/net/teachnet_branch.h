// One TeachNet branch (docs/paper_facts.md §1; TeachNet has two unshared ones, human and robot):
//   stem:   Conv7 s2 p3 (1 -> C0) BN ReLU, MaxPool3 s2           96 -> 48 -> 23
//   stage:  x1 = CBR3(x) (Cin -> C); x2 = CBR3(CBR3(x1)); y = CBR1 s2 (x1 + x2)   H -> ceil(H/2)
//           (CBR = conv, BN, ReLU; stages of 128, 256, 512: 23 -> 12 -> 6 -> 3)
//   fc:     flatten (512 x 3 x 3 = 4608 for 96 input; 8192 = 512 x 4 x 4 for the release's 100)
//           -> [FC w BN ReLU for w in fc_widths] = the embedding e (N, 128)
//   head:   Linear 128 -> 22 = joint output (no activation)
// Our MaxPool2d has no padding, so a 96 input ends at 3x3 (the FC input is sized from it).
// forward() returns the embedding and the joint output; backward() takes their gradients.
#pragma once

#include <memory>
#include <vector>

#include "nn/exec_context.h"
#include "nn/layers/max_pool2d.h"
#include "nn/net/blocks.h"
#include "nn/param.h"

namespace transteleop {

// TeachNet (docs/paper_facts.md §1), per branch: stem Conv7 s2 (stem_channels) BN ReLU MaxPool3 s2;
// one stage per entry of stage_channels; FC widths (BN ReLU each), the last is the embedding.
struct TeachNetConfig {
  int image_size = 96;
  int joints = 22;
  int stem_channels = 64;
  std::vector<int> stage_channels = {128, 256, 512};
  std::vector<int> fc_widths = {512, 256, 128};
};

template <typename T>
class TeachNetBranchT {
 public:
  explicit TeachNetBranchT(const TeachNetConfig& config);

  struct Outputs {
    const TensorT<T>* embedding;  // (N, fc_widths.back())
    const TensorT<T>* joints;     // (N, J)
  };
  Outputs forward(ExecContext& ctx, const TensorT<T>& image);  // image (N, 1, S, S)
  // Either gradient may be empty (size 0): that output gets no gradient. dx is not computed
  // (the input is data).
  void backward(ExecContext& ctx, const TensorT<T>& d_embedding, const TensorT<T>& d_joints);

  std::vector<ParamRefT<T>> params();   // stem.conv.weight, stage0.x1.conv.weight, ..., head.weight
  std::vector<ParamRefT<T>> buffers();  // BN running statistics
  int flat_features() const { return flat_; }

 private:
  template <typename Get>
  std::vector<ParamRefT<T>> collect(Get get);  // stem, stages and FC layers, not the head

  struct Stage {
    Stage(int cin, int c);
    ConvBlockT<T> x1, x2a, x2b, down;
    TensorT<T> sum, g_sum, g_x1, g_in;  // (N, C, H, W) x1 + x2 and gradients
  };
  TeachNetConfig config_;
  int flat_ = 0;
  std::unique_ptr<ConvBlockT<T>> stem_;
  MaxPool2dT<T> pool_{3, 2};
  typename MaxPool2dT<T>::Cache pool_cache_;
  std::vector<std::unique_ptr<Stage>> stages_;
  std::vector<std::unique_ptr<LinearBlockT<T>>> fc_;
  LinearT<T> head_;
  typename LinearT<T>::Cache head_cache_;
  TensorT<T> pooled_, flat_in_, joints_, g_a_, g_b_, g_emb_;
  Shape map_shape_;
};

using TeachNetBranch = TeachNetBranchT<float>;

}  // namespace transteleop
