// Adam against torch.optim.Adam over several steps: tests/train/adam_reference.py draws two
// parameters and a gradient per step (independent of the parameters, magnitudes 1e-9 .. 10, some
// exactly 0), runs PyTorch's Adam on them (the learning rate halved halfway), and dumps the
// parameters after every step and the final moments. Our Adam takes the same gradients and must
// follow, within roundings: the two write the same formula in a different order of operations
// (PyTorch divides sqrt(v) by sqrt(1 - b2^t), we multiply v by 1 / (1 - b2^t) under the root),
// and ours rounds b2 to float before taking 1 - b2 where PyTorch rounds 1 - b2 (for b2 = 0.999,
// float(0.999) = 0.99900001287, so g^2 weighs 0.00099998713 instead of 0.001: v is 1.3e-5 low,
// relatively, and the update 6.4e-6 high). A wrong placement of eps, of the bias correction or of
// the weight decay (PyTorch's L2 in the gradient, not AdamW's decay of p) moves a parameter by a
// sizeable part of lr in one step.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "tests/train/model/tensor_file.h"
#include "train/optim/adam.h"

namespace transteleop {
namespace {

constexpr int kSteps = 8;

void expect_adam_matches_pytorch(const AdamOptions& o) {
  if (!testing::have_torch())
    GTEST_SKIP() << "skipped: " << testing::kPython << " cannot import torch (install Debian's "
                 << "python3-torch to run the checks against PyTorch)";
  const TempDir dir;
  const auto ref = testing::run_torch_script(
      "adam_reference.py", dir, "adam.bin",
      str("--lr ", o.lr, " --beta1 ", o.beta1, " --beta2 ", o.beta2, " --eps ", o.eps,
          " --weight-decay ", o.weight_decay, " --steps ", kSteps));
  std::map<std::string, Tensor> p, g;
  std::vector<ParamRef> refs;
  for (const std::string n : {"a", "b"}) {
    p[n].copy_from(ref.at("init:" + n));
    g[n].resize(p[n].shape());
    refs.push_back({n, &p[n], &g[n]});
  }
  Adam adam(refs, o);
  ThreadPool pool(2);
  for (int k = 1; k <= kSteps; ++k) {
    if (k == kSteps / 2 + 1) adam.set_lr(o.lr / 2);
    for (auto& [n, grad] : g) grad.copy_from(ref.at(str("grad:", n, ":", k)));
    adam.step(pool);
    // The update is at most a few lr: allow a few float roundings of p and 1e-5 of lr, per step.
    for (auto& [n, value] : p) {
      const Tensor& want = ref.at(str("param:", n, ":", k));
      int64_t bad = 0, first_bad = -1;
      for (int64_t i = 0; i < want.size(); ++i) {
        const double tol = k * (4e-7 * std::abs(want[i]) + 1e-5 * o.lr);
        if (!(std::abs(double(value[i]) - want[i]) <= tol) && bad++ == 0) first_bad = i;
      }
      EXPECT_EQ(bad, 0) << n << " after step " << k << ": " << bad << " of " << want.size()
                        << " values off, first at " << first_bad << ": ours " << value[first_bad]
                        << ", PyTorch " << want[first_bad];
    }
  }
  EXPECT_EQ(adam.steps(), kSteps);
  // The moments, under the names a checkpoint stores them by.
  for (auto& s : adam.state()) {
    const std::string param = s.name.substr(0, s.name.find('.'));
    const std::string slot = s.name.substr(s.name.find('.') + 1);
    const Tensor& want = ref.at(slot + ":" + param);
    EXPECT_LT(testing::rel_error(*s.tensor, want), slot == "exp_avg" ? 1e-6 : 3e-5) << s.name;
  }
}

TEST(AdamTorchTest, PaperSettingsFollowPyTorchOverSteps) {
  expect_adam_matches_pytorch(AdamOptions{0.002, 0.5, 0.999, 1e-8, 0});
}

// Tiny gradients next to eps = 1e-6, and L2 weight decay added to the gradient.
TEST(AdamTorchTest, WeightDecayAndLargeEpsFollowPyTorchOverSteps) {
  expect_adam_matches_pytorch(AdamOptions{0.01, 0.8, 0.95, 1e-6, 0.05});
}

}  // namespace
}  // namespace transteleop
