// Whole-network check against an independent implementation: tests/train/torch_reference.py
// (Debian's python3-torch) builds the same compact Transteleop (STN on, dropout 0), and dumps
// its weights, a batch of 2, the outputs, the loss L_recon + 10 L_joint and every parameter
// gradient; our network loads the weights, runs the same step on the fast fp32 path and is
// compared tensor by tensor (relative error = |ours - ref| / |ref| in the 2-norm).
//
// The 1e-4-in-fp32 target of the issue is not reachable on this step by any fp32 code: PyTorch's
// own fp32 gradients differ from its float64 gradients (same weights, same batch) by up to 1.3%
// with eval-mode BN and 3.5% with training-mode BN at batch 2 (BatchNorm1d then normalises the
// difference of two samples, a cancellation; the decoder's backward sums random-sign gradients).
// So each tensor is compared with PyTorch's float64 result and must be as close as PyTorch's fp32
// result is (within 2x, or 1e-4 where that is larger); a wrong backward is off by O(1). The
// forward (outputs, loss) is well conditioned and must match PyTorch fp32 directly to 2e-4.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "nn/net/transteleop_net.h"
#include "tests/train/model/tensor_file.h"
#include "train/losses/transteleop_loss.h"

namespace transteleop {
namespace {

using testing::have_torch;
using testing::kPython;
using testing::rel_error;

std::map<std::string, Tensor> torch_dump(const std::string& flags) {
  const TempDir dir;
  return testing::run_torch_script("torch_reference.py dump", dir, "dump.bin",
                                   "--variant compact --batch 2 --seed 0 " + flags);
}

// Our outputs, loss, gradients and updated BN buffers under the names the dump uses.
std::map<std::string, Tensor> run_ours(const std::map<std::string, Tensor>& ref, bool training,
                                       bool winograd) {
  TransteleopConfig cfg;
  cfg.dropout = 0;
  TransteleopNet net(cfg);
  int torch_params = 0;
  for (auto& [name, t] : ref) torch_params += name.rfind("param:", 0) == 0;
  EXPECT_EQ(int(net.params().size()), torch_params) << "parameter lists differ";
  for (auto& p : net.params()) {
    const Tensor& t = ref.at("param:" + p.name);
    TT_CHECK(t.size() == p.value->size(), "size of ", p.name);
    std::copy(t.data(), t.data() + t.size(), p.value->data());
  }
  for (auto& b : net.buffers()) {
    const Tensor& t = ref.at("buffer:" + b.name);
    std::copy(t.data(), t.data() + t.size(), b.value->data());
  }
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  ctx.training = training;
  ctx.winograd = winograd;
  Rng rng(0);
  auto out = net.forward(ctx, ref.at("input"), &rng);
  Tensor d_image, d_joints;
  const HandLoss loss = hand_loss({}, *out.image, *out.joints, ref.at("target_image"),
                                  ref.at("alpha"), ref.at("target_joints"), &d_image, &d_joints);
  for (auto& p : net.params()) p.grad->zero();
  net.backward(ctx, d_image, d_joints);
  std::map<std::string, Tensor> r;
  r["out_image"].copy_from(*out.image);
  r["out_joints"].copy_from(*out.joints);
  r["loss"].resize({1});
  r["loss"][0] = float(loss.total);
  for (auto& p : net.params()) r["grad:" + p.name].copy_from(*p.grad);
  for (auto& b : net.buffers()) r["buffer_after:" + b.name].copy_from(*b.value);
  return r;
}

// Compares our fp32 step with PyTorch's fp32 and float64 steps on the same weights and batch,
// twice: with the direct convolution kernels (PyTorch's algorithm: everything checked, outputs
// and loss also directly against PyTorch fp32), and with the Winograd kernels our training uses
// by default for the residual convs (they round differently from a direct sum: every tensor is
// held to the same bound against float64, the outputs to 1e-3 of PyTorch fp32).
void compare_with_pytorch(bool training) {
  const std::string mode = training ? "" : "--eval";
  const auto ref32 = torch_dump(mode);
  const auto ref64 = torch_dump(mode + " --double");
  for (const bool winograd : {false, true}) {
    const auto ours = run_ours(ref32, training, winograd);
    const char* kernels = winograd ? "winograd" : "direct";
    const auto c = testing::expect_as_close_as_pytorch(ours, ref32, ref64, kernels);
    EXPECT_EQ(testing::count_prefixed(ours, "grad:"), testing::count_prefixed(ref32, "grad:"));
    // The forward is well conditioned: outputs and loss match PyTorch fp32 directly.
    for (const char* name : {"out_image", "out_joints", "loss"})
      EXPECT_LT(rel_error(ours.at(name), ref32.at(name)), winograd ? 1e-3 : 2e-4)
          << kernels << " " << name;
    std::printf(
        "%s mode, %s kernels: %zu tensors; worst (ours vs f64) / max(torch f32 vs f64, 1e-4) = "
        "%.3g (%s); worst ours vs torch f32 = %.3g\n",
        training ? "train" : "eval", kernels, ours.size(), c.worst_ratio, c.worst_name.c_str(),
        c.worst_direct);
  }
}

TEST(TransteleopTorchTest, EvalModeStepMatchesPyTorch) {
  if (!have_torch())
    GTEST_SKIP() << "skipped: " << kPython << " cannot import torch (install Debian's "
                 << "python3-torch to run the whole-network check against PyTorch)";
  compare_with_pytorch(false);
}

TEST(TransteleopTorchTest, TrainModeStepMatchesPyTorch) {
  if (!have_torch())
    GTEST_SKIP() << "skipped: " << kPython << " cannot import torch (install Debian's "
                 << "python3-torch to run the whole-network check against PyTorch)";
  compare_with_pytorch(true);
}

}  // namespace
}  // namespace transteleop
