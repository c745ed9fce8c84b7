// L_hand = lambda_recon * L_recon + lambda_joint * L_joint (docs/paper_facts.md §2: 1 and 10), with
// L_recon the keypoint-weighted reconstruction loss and L_joint the MSE over the joints.
#pragma once

#include "nn/tensor.h"
#include "train/losses/mse_loss.h"
#include "train/losses/reconstruction_loss.h"

namespace transteleop {

struct HandLossWeights {
  double recon = 1.0;
  double joint = 10.0;
  ReconstructionNorm norm = ReconstructionNorm::kL2;
};

struct HandLoss {
  double recon, joint, total;
};

// Writes dL/d(image) and dL/d(joints) (the network's backward inputs).
inline HandLoss hand_loss(const HandLossWeights& w, const Tensor& image, const Tensor& joints,
                          const Tensor& target_image, const Tensor& alpha,
                          const Tensor& target_joints, Tensor* d_image, Tensor* d_joints) {
  HandLoss l;
  l.recon = reconstruction_loss(w.norm, image, target_image, alpha, d_image);
  l.joint = mse_loss(joints, target_joints, d_joints);
  for (int64_t i = 0; i < d_image->size(); ++i) (*d_image)[i] *= float(w.recon);
  for (int64_t i = 0; i < d_joints->size(); ++i) (*d_joints)[i] *= float(w.joint);
  l.total = w.recon * l.recon + w.joint * l.joint;
  return l;
}

}  // namespace transteleop
