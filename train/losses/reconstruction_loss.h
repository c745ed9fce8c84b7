// The keypoint-weighted image reconstruction loss (paper eq. for L_recon, docs/paper_facts.md §2):
//   L2 (paper):   L = (1/M) sum_i alpha_i (target_i - pred_i)^2
//   L1 (release): L = (1/M) sum_i alpha_i |target_i - pred_i|
// over all M = N*C*H*W values; alpha in [0, 1] has the image's shape (1 at keypoints).
// Returns L; writes dL/dpred into dpred when it is not null.
#pragma once

#include <cmath>

#include "nn/tensor.h"

namespace transteleop {

enum class ReconstructionNorm { kL2, kL1 };

template <typename T>
T reconstruction_loss(ReconstructionNorm norm, const TensorT<T>& pred, const TensorT<T>& target,
                      const TensorT<T>& alpha, TensorT<T>* dpred) {
  TT_CHECK(pred.shape() == target.shape() && pred.shape() == alpha.shape(),
           "reconstruction loss: pred ", pred.shape(), " target ", target.shape(), " alpha ",
           alpha.shape(), " must match");
  const int64_t M = pred.size();
  if (dpred) dpred->resize(pred.shape());
  double sum = 0;
  for (int64_t i = 0; i < M; ++i) {
    const double r = double(pred[i]) - double(target[i]);
    if (norm == ReconstructionNorm::kL2) {
      sum += alpha[i] * r * r;
      if (dpred) (*dpred)[i] = T(2 * alpha[i] * r / M);
    } else {
      sum += alpha[i] * std::abs(r);
      // Subgradient 0 at r = 0 (as PyTorch's sign()).
      if (dpred) (*dpred)[i] = T(alpha[i] * (r > 0 ? 1.0 : (r < 0 ? -1.0 : 0.0)) / M);
    }
  }
  return T(sum / M);
}

}  // namespace transteleop
