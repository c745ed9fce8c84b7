// The paper-size Transteleop (docs/paper_facts.md §1: Z_pose 8192, Z_R = F = 18432 read by the
// decoder directly, joint module 8192, about 450 M parameters) against PyTorch: one forward and
// backward on a batch of 2. tests/train/paper_net_reference.py builds the same network; both
// compute the weights from their names with one formula (fill_hashed below), so no weights pass
// through a file, and PyTorch dumps the BN running statistics, the outputs, the loss, random
// gradients of the two outputs to start the backward from and, per parameter, its gradient's
// 2-norm and its values at up to 65536 spread indices.
//
// BatchNorm runs in eval mode, on the running statistics of another batch. In training mode, at
// a batch of 2, each BatchNorm1d sees two samples: every feature's output is about +-1 and the
// gradient through it is the eps term's alone, largest where the two samples nearly agree, so
// the result is rounding noise amplified (PyTorch's own fp32 and float64 gradients of this net
// disagree entirely). Training-mode BN is checked at batch 2 on the compact net, whose
// transteleop_torch_test.cc holds each tensor to PyTorch's float64 result.
//
// There is no float64 reference here (in float64 the network would not fit a CI machine's
// memory): the outputs and gradients are compared with PyTorch's fp32 ones directly. The forward
// is well conditioned (1e-3, the Winograd kernels' rounding included); a gradient must be within
// 10% of PyTorch's, in its sampled values and in its norm: a few times the fp32 noise of this
// step (ours and PyTorch's, each against float64), far below the O(1) error of a wrong backward.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "core/crc32.h"
#include "nn/net/transteleop_net.h"
#include "tests/train/model/tensor_file.h"
#include "train/losses/transteleop_loss.h"

namespace transteleop {
namespace {

constexpr double kHalfWidth =
    0.034641016151377546;  // 0.02 sqrt(3): uniform on [-h, h) has std 0.02
constexpr int64_t kSamples = 65536;
constexpr int64_t kPeriod =
    65521;  // a prime: each row of a weight is a distinct shift of the table

// paper_net_reference.py's hashed_values: value i of `name` is entry i mod kPeriod of the name's
// table, entry j a 32-bit hash x of (crc32(name), j), u = x / 2^31 - 1 in [-1, 1), then u h
// (1 + u h for a BN gamma), computed in double and rounded to float; biases 0 (the STN's last
// one the identity transform).
void fill_hashed(const std::string& name, Tensor* t) {
  if (name.size() >= 4 && name.compare(name.size() - 4, 4, "bias") == 0) {
    t->zero();
    if (name == "stn.fc3.fc.bias")
      for (int i : {0, 4}) (*t)[i] = 1;
    return;
  }
  const uint64_t seed = crc32_update(0, reinterpret_cast<const uint8_t*>(name.data()), name.size());
  const bool gamma =
      name.find(".bn.") != std::string::npos && name.compare(name.size() - 7, 7, ".weight") == 0;
  std::vector<float> table(std::min<int64_t>(t->size(), kPeriod));
  for (size_t j = 0; j < table.size(); ++j) {
    uint64_t x = (uint64_t(j) * 0x9E3779B1u + seed) & 0xFFFFFFFFu;
    x ^= x >> 16;
    x = (x * 0x7FEB352Du) & 0xFFFFFFFFu;
    x ^= x >> 15;
    x = (x * 0x2C1B3C6Du) & 0xFFFFFFFFu;
    x ^= x >> 16;
    const double u = double(x) * 0x1p-31 - 1.0;
    table[j] = float(gamma ? u * kHalfWidth + 1.0 : u * kHalfWidth);
  }
  float* v = t->data();
  for (int64_t i = 0; i < t->size(); i += kPeriod)
    std::copy(table.begin(), table.begin() + std::min<int64_t>(kPeriod, t->size() - i), v + i);
}

// The values of t at paper_net_reference.py's sample_indices: floor(k n / 65536), or all.
Tensor sample(const Tensor& t) {
  const int64_t n = t.size();
  Tensor s({int(std::min(n, kSamples))});
  for (int64_t k = 0; k < s.size(); ++k) s[k] = t[n <= kSamples ? k : k * n / kSamples];
  return s;
}

double norm(const Tensor& t) {
  double s = 0;
  for (int64_t i = 0; i < t.size(); ++i) s += double(t[i]) * t[i];
  return std::sqrt(s);
}

TEST(PaperNetTorchTest, ForwardBackwardMatchesPyTorch) {
  if (!testing::have_torch())
    GTEST_SKIP() << "skipped: " << testing::kPython << " cannot import torch (install Debian's "
                 << "python3-torch to run the checks against PyTorch)";
  std::map<std::string, Tensor> ref;
  {
    const TempDir dir;
    ref =
        testing::run_torch_script("paper_net_reference.py", dir, "paper.bin", "--batch 2 --seed 0");
  }
  TransteleopConfig cfg;
  cfg.variant = TransteleopVariant::kPaper;
  cfg.dropout = 0;
  TransteleopNet net(cfg);
  EXPECT_EQ(net.config().zr_width, 18432) << "the decoder reads Z_R directly";
  EXPECT_EQ(int(net.params().size()), testing::count_prefixed(ref, "grad_norm:"))
      << "parameter lists differ";
  ThreadPool pool(2);
  for (auto& p : net.params()) {
    fill_hashed(p.name, p.value);
    const Tensor& want = ref.at("weight_sample:" + p.name);
    const Tensor got = sample(*p.value);
    for (int64_t k = 0; k < want.size(); ++k)
      ASSERT_EQ(got[k], want[k]) << p.name << " sample " << k << ": the two weight formulas differ";
  }

  for (auto& b : net.buffers()) b.value->copy_from(ref.at("buffer:" + b.name));

  ExecContext ctx(&pool);
  ctx.training = false;
  Rng rng(0);
  const auto out = net.forward(ctx, ref.at("input"), &rng);
  Tensor d_image, d_joints;
  const HandLoss loss = hand_loss({}, *out.image, *out.joints, ref.at("target_image"),
                                  ref.at("alpha"), ref.at("target_joints"), &d_image, &d_joints);
  for (auto& p : net.params()) p.grad->zero();
  // From PyTorch's random output gradients: both heads weigh in (see paper_net_reference.py).
  net.backward(ctx, ref.at("d_image"), ref.at("d_joints"));

  // The forward.
  EXPECT_LT(testing::rel_error(*out.image, ref.at("out_image")), 1e-3);
  EXPECT_LT(testing::rel_error(*out.joints, ref.at("out_joints")), 1e-3);
  EXPECT_NEAR(loss.total, ref.at("loss")[0], 1e-3 * ref.at("loss")[0]);

  // The backward, parameter by parameter.
  double worst = 0;
  std::string worst_name;
  for (auto& p : net.params()) {
    const Tensor got = sample(*p.grad);
    const Tensor& want = ref.at("grad_sample:" + p.name);
    const double want_norm = ref.at("grad_norm:" + p.name)[0];
    const double e_sample = testing::rel_error(got, want);
    const double e_norm = std::abs(norm(*p.grad) - want_norm) / std::max(want_norm, 1e-30);
    EXPECT_LT(e_sample, 0.1) << p.name << ": sampled gradient";
    EXPECT_LT(e_norm, 0.1) << p.name << ": gradient norm, ours " << norm(*p.grad) << ", PyTorch "
                           << want_norm;
    if (std::max(e_sample, e_norm) > worst) worst = std::max(e_sample, e_norm), worst_name = p.name;
  }
  std::printf("%zu parameters; worst gradient error against PyTorch fp32 %.3g (%s)\n",
              net.params().size(), worst, worst_name.c_str());
}

}  // namespace
}  // namespace transteleop
