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
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "nn/net/transteleop_net.h"
#include "tests/train/model/tensor_file.h"
#include "train/losses/transteleop_loss.h"

namespace transteleop {
namespace {

constexpr const char* kPython = "/usr/bin/python3";  // Debian's, where python3-torch installs

bool have_torch() {
  return std::system((std::string(kPython) + " -c 'import torch' > /dev/null 2>&1").c_str()) == 0;
}

std::map<std::string, Tensor> torch_dump(const std::string& flags) {
  const std::string script = std::string(TT_SOURCE_DIR) + "/tests/train/torch_reference.py";
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("tt_train_torch_" + std::to_string(getpid()) + ".bin")).string();
  const std::string cmd = std::string(kPython) + " " + script + " dump " + path +
                          " --variant compact --batch 2 --seed 0 " + flags + " > /dev/null";
  if (std::system(cmd.c_str()) != 0) throw Error(str("failed: ", cmd));
  auto t = testing::read_tensor_file(path);
  std::filesystem::remove(path);
  return t;
}

double rel_error(const Tensor& ours, const Tensor& ref) {
  TT_CHECK(ours.size() == ref.size(), "size mismatch");
  double d = 0, n = 0;
  for (int64_t i = 0; i < ref.size(); ++i) {
    d += std::pow(double(ours[i]) - ref[i], 2);
    n += double(ref[i]) * ref[i];
  }
  return std::sqrt(d / std::max(n, 1e-60));
}

// Our outputs, loss, gradients and updated BN buffers under the names the dump uses.
std::map<std::string, Tensor> run_ours(const std::map<std::string, Tensor>& ref, bool training, bool winograd) {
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
    int grads = 0;
    double worst_ratio = 0, worst_direct = 0;
    std::string worst_name;
    for (auto& [name, t] : ours) {
      grads += name.rfind("grad:", 0) == 0;
      const double e_ours = rel_error(t, ref64.at(name));
      const double e_torch = rel_error(ref32.at(name), ref64.at(name));
      if (e_torch > 0.5) {
        // PyTorch's fp32 value is noise around an exact zero (a bias in front of a training-mode
        // BatchNorm, whose gradient vanishes): ours must be noise of the same size.
        double n_ours = 0, n_torch = 0;
        for (int64_t i = 0; i < t.size(); ++i) {
          n_ours += double(t[i]) * t[i];
          n_torch += double(ref32.at(name)[i]) * ref32.at(name)[i];
        }
        EXPECT_LE(std::sqrt(n_ours), 10 * std::sqrt(n_torch) + 1e-12) << kernels << " " << name << " should vanish";
        continue;
      }
      EXPECT_LE(e_ours, std::max(2 * e_torch, 1e-4))
          << kernels << " " << name << ": ours vs float64 " << e_ours << ", PyTorch fp32 vs float64 " << e_torch;
      worst_direct = std::max(worst_direct, rel_error(t, ref32.at(name)));
      const double ratio = e_ours / std::max(e_torch, 1e-4);
      if (ratio > worst_ratio) worst_ratio = ratio, worst_name = name;
    }
    EXPECT_EQ(grads, int(std::count_if(ref32.begin(), ref32.end(), [](auto& kv) {
                return kv.first.rfind("grad:", 0) == 0;
              })));
    // The forward is well conditioned: outputs and loss match PyTorch fp32 directly.
    for (const char* name : {"out_image", "out_joints", "loss"})
      EXPECT_LT(rel_error(ours.at(name), ref32.at(name)), winograd ? 1e-3 : 2e-4) << kernels << " " << name;
    std::printf("%s mode, %s kernels: %zu tensors; worst (ours vs f64) / max(torch f32 vs f64, 1e-4) = "
                "%.3g (%s); worst ours vs torch f32 = %.3g\n",
                training ? "train" : "eval", kernels, ours.size(), worst_ratio, worst_name.c_str(), worst_direct);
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
