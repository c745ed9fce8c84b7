// GANteleop's training step against PyTorch: tests/train/ganteleop_reference.py builds the same
// generator (the compact Transteleop, dropout 0) and PatchGAN discriminator, runs one step on a
// batch of 2 (D's step on real and detached fake images, D's Adam update, G's step through the
// updated D) in fp32 and in float64, and dumps the weights, the batch, the loss terms, D's
// gradients at its step, G's gradients at its step and every BN buffer after the step. Our
// GanteleopModel loads the weights and takes the same step; the gradients are caught by the
// reducer (called right before each optimizer's step), and every tensor (losses, gradients,
// buffers) is held to PyTorch's float64 result within kNoiseFactor times PyTorch's own fp32 error
// (tensor_file.h). That factor is wider than the compact Transteleop test's 2: this step's fp32
// noise is larger and less even (G's gradients pass through training-mode BatchNorm1d on 2
// samples and through the L1 term's sign, which flips where |fake - real| is within rounding;
// D's first Adam step is lr sign(g), a coin flip where g is rounding noise, and G's adversarial
// loss is taken through the updated D), while a wrong label or a wrong backward is off by O(1).
// The residual convs run on the direct kernels, PyTorch's algorithm (transteleop_torch_test.cc
// checks the Winograd ones).
//
// With real and fake labels swapped, D's logit gradients sigmoid(x) - t change sign: every D
// gradient is off by O(1). G's image gradient is mostly the L1 term's (x150), so a second step
// keeps only the adversarial term, where every G gradient is the one D passes back.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>

#include "tests/train/model/model_test_support.h"
#include "tests/train/model/tensor_file.h"
#include "train/model/ganteleop_model.h"

namespace transteleop {
namespace {

constexpr double kNoiseFactor = 8;

struct GanStep {
  bool conditional = false;
  double recon_weight = 150, joint_weight = 10, gan_weight = 1;  // the release's weights

  std::string flags() const {
    return str(conditional ? "--conditional " : "", "--recon-weight ", recon_weight,
               " --joint-weight ", joint_weight, " --gan-weight ", gan_weight);
  }
};

// Our loss terms, gradients at each reduce and buffers after the step, named as in the dump.
std::map<std::string, Tensor> run_ours(const GanStep& s, const std::map<std::string, Tensor>& ref) {
  ModelConfig c = default_model_config(ModelKind::kGanteleop);
  c.net.dropout = 0;
  c.joint_output = JointOutput::kRadians;  // the reference's joint loss is on the raw output
  c.discriminator.conditional = s.conditional;
  c.loss.recon_weight = s.recon_weight;
  c.loss.joint_weight = s.joint_weight;
  c.loss.gan_weight = s.gan_weight;
  GanteleopModel model(c);
  EXPECT_EQ(int(model.params().size()), testing::count_prefixed(ref, "param:"))
      << "parameter lists differ";
  for (auto& p : model.params()) p.value->copy_from(ref.at("param:" + p.name));
  for (auto& b : model.buffers()) b.value->copy_from(ref.at("buffer:" + b.name));
  Batch batch;
  batch.human.copy_from(ref.at("input"));
  batch.robot.copy_from(ref.at("robot"));
  batch.alpha.copy_from(ref.at("alpha"));
  batch.joints.copy_from(ref.at("joints"));
  batch.sample_index = {0, 1};
  batch.global_size = 2;

  ThreadPool pool(2);
  ExecContext ctx(&pool);
  ctx.winograd = false;  // PyTorch's algorithm for the residual convs (see the file comment)
  Rng rng(0);
  std::map<std::string, Tensor> r;
  int reduces = 0;
  const auto terms = model.train_step(ctx, batch, &rng, [&](const std::vector<ParamRef>& group) {
    ++reduces;
    for (auto& p : group) r["grad:" + p.name].copy_from(*p.grad);
  });
  EXPECT_EQ(reduces, 2);
  for (const char* name : {"total", "recon", "joint", "gan", "d_real", "d_fake"}) {
    r[str("loss:", name)].resize({1});
    r[str("loss:", name)][0] = float(testing::term(terms, name));
  }
  for (auto& b : model.buffers()) r["buffer_after:" + b.name].copy_from(*b.value);
  return r;
}

void expect_step_matches_pytorch(const GanStep& s) {
  if (!testing::have_torch())
    GTEST_SKIP() << "skipped: " << testing::kPython << " cannot import torch (install Debian's "
                 << "python3-torch to run the checks against PyTorch)";
  const TempDir dir;
  const auto ref32 = testing::run_torch_script("ganteleop_reference.py", dir, "f32.bin", s.flags());
  const auto ref64 =
      testing::run_torch_script("ganteleop_reference.py", dir, "f64.bin", s.flags() + " --double");
  const auto ours = run_ours(s, ref32);
  const auto c = testing::expect_as_close_as_pytorch(ours, ref32, ref64, "", kNoiseFactor);
  EXPECT_EQ(testing::count_prefixed(ours, "grad:disc."),
            testing::count_prefixed(ref32, "grad:disc."));
  EXPECT_EQ(testing::count_prefixed(ours, "grad:gen."),
            testing::count_prefixed(ref32, "grad:gen."));
  std::printf(
      "%zu tensors; worst (ours vs f64) / max(torch f32 vs f64, 1e-4) = %.3g (%s); worst ours vs "
      "torch f32 = %.3g\n",
      ours.size(), c.worst_ratio, c.worst_name.c_str(), c.worst_direct);
}

TEST(GanteleopTorchTest, ReleaseStepMatchesPyTorch) { expect_step_matches_pytorch(GanStep{}); }

// Only the adversarial term, D conditional (on the human image and G's image stacked): G's
// gradients are all D's input gradient, through the concatenation's image channel.
TEST(GanteleopTorchTest, ConditionalAdversarialStepMatchesPyTorch) {
  expect_step_matches_pytorch(GanStep{true, 0, 0, 1});
}

}  // namespace
}  // namespace transteleop
