#include "runtime/engine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/thread_pool.h"
#include "nn/exec_context.h"
#include "runtime/model_file.h"
#include "tests/core/temp_dir.h"
#include "tests/runtime/test_models.h"

namespace transteleop {
namespace {

using testing_models::random_generator;
using testing_models::random_input;
using testing_models::small_net;

// The trained generator's eval-mode forward (BatchNorm on running statistics, no dropout), mapped
// to radians as the trainer's predict_joints does.
std::vector<float> reference_joints(testing_models::RandomGenerator& g, const std::vector<float>& x) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  ctx.training = false;
  const int S = g.net->config().image_size;
  Tensor image({1, 1, S, S});
  std::copy(x.begin(), x.end(), image.data());
  Rng rng(1);
  const TransteleopNet::Outputs out = g.net->forward(ctx, image, &rng);
  Tensor theta;
  g.joint_map.to_radians(*out.joints, &theta);
  return std::vector<float>(theta.data(), theta.data() + theta.size());
}

double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(double(a[i]) - double(b[i])));
  return m;
}

struct Case {
  bool stn;
  JointOutput mode;
  int threads;
  bool winograd = true;  // the residual convs on FrozenWinograd3x3, else on oneDNN's direct kernels
};

class EngineMatchesTrainer : public ::testing::TestWithParam<Case> {};

TEST_P(EngineMatchesTrainer, Fp32To1e4) {
  const Case c = GetParam();
  auto g = random_generator(small_net(c.stn), 11, c.mode);
  InferenceEngine engine(fold_transteleop(g.net->config(), g.tensors, g.joint_map, g.info),
                         {.threads = c.threads, .winograd = c.winograd});
  EXPECT_EQ(engine.precision_description(), "fp32");
  EXPECT_EQ(engine.winograd_layers(), c.winograd ? 2 * small_net(c.stn).residual_blocks : 0);
  double scale = 0;
  for (uint64_t s = 0; s < 4; ++s) {
    const std::vector<float> x = random_input(96, 100 + s);
    const std::vector<float> want = reference_joints(g, x);
    std::vector<float> got(22);
    engine.run(x.data(), got.data());
    EXPECT_LT(max_abs_diff(got, want), 1e-4) << "input " << s;
    for (float v : want) scale = std::max(scale, double(std::abs(v)));
  }
  EXPECT_GT(scale, 0.1);  // the outputs are not all near zero, so the bound means something
  EXPECT_EQ(engine.warped_input() != nullptr, c.stn);
}

INSTANTIATE_TEST_SUITE_P(Variants, EngineMatchesTrainer,
                         ::testing::Values(Case{true, JointOutput::kNormalized, 1},
                                           Case{true, JointOutput::kRadians, 2},
                                           Case{false, JointOutput::kNormalized, 2},
                                           Case{false, JointOutput::kRadians, 1},
                                           Case{true, JointOutput::kNormalized, 1, false},
                                           Case{false, JointOutput::kRadians, 2, false}));

TEST(EngineTest, DifferentInputsGiveDifferentJoints) {
  auto g = random_generator(small_net(true), 12);
  InferenceEngine engine(fold_transteleop(g.net->config(), g.tensors, g.joint_map, g.info));
  std::vector<float> a(22), b(22);
  const std::vector<float> near(96 * 96, -0.5f);  // a hand filling the crop against the blob
  engine.run(random_input(96, 1).data(), a.data());
  engine.run(near.data(), b.data());
  EXPECT_GT(max_abs_diff(a, b), 1e-3);
  // And the same input twice gives the same joints exactly (no state carried between frames).
  std::vector<float> a2(22);
  engine.run(random_input(96, 1).data(), a2.data());
  EXPECT_EQ(a, a2);
}

TEST(EngineTest, FileRoundTripRunsBitIdentically) {
  auto g = random_generator(small_net(true), 13);
  const InferenceModel m = fold_transteleop(g.net->config(), g.tensors, g.joint_map, g.info);
  const TempDir dir;
  const std::string path = (dir.path() / "model.ttm").string();
  write_model_file(path, m);
  InferenceEngine from_memory(m), from_file(read_model_file(path));
  const std::vector<float> x = random_input(96, 5);
  std::vector<float> a(22), b(22);
  from_memory.run(x.data(), a.data());
  from_file.run(x.data(), b.data());
  EXPECT_EQ(a, b);
}

// bf16 against fp32 on random generators, whose unnormalised activations amplify rounding far more
// than a trained model's (docs/model_format.md states the bound measured on a trained one): within
// 15% of the outputs' scale, and the native and emulated paths within 3% of it of each other: they
// multiply the same bf16 operands, but a different order of fp32 sums can flip the bf16 rounding
// of a later layer's input, which these networks amplify (1-2% seen, depending on the build's
// floating-point contraction); a wrong operand layout would be off by the whole scale.
TEST(EngineTest, Bf16NativeAndEmulatedStayCloseToFp32) {
  auto g = random_generator(small_net(true), 14);
  InferenceEngine fp32(fold_transteleop(g.net->config(), g.tensors, g.joint_map, g.info));
  const InferenceModel m16 = fold_transteleop(g.net->config(), g.tensors, g.joint_map, g.info,
                                              {.precision = ModelPrecision::kBf16});
  for (bool winograd : {true, false}) {
    SCOPED_TRACE(winograd ? "residual convs on Winograd" : "residual convs on oneDNN");
    InferenceEngine emulated(m16, {.threads = 1, .force_bf16_emulation = true, .winograd = winograd});
    InferenceEngine native(m16, {.threads = 2, .winograd = winograd});
    EXPECT_EQ(native.winograd_layers(), winograd ? 4 : 0);
    EXPECT_TRUE(emulated.bf16_emulated());
    EXPECT_EQ(native.bf16_emulated(), !cpu_has_native_bf16());
    EXPECT_NE(emulated.precision_description().find("emulated"), std::string::npos);
    double worst = 0, paths = 0, scale = 0;
    for (uint64_t s = 0; s < 4; ++s) {
      const std::vector<float> x = random_input(96, 200 + s);
      std::vector<float> a(22), e(22), n(22);
      fp32.run(x.data(), a.data());
      emulated.run(x.data(), e.data());
      native.run(x.data(), n.data());
      worst = std::max({worst, max_abs_diff(a, e), max_abs_diff(a, n)});
      paths = std::max(paths, max_abs_diff(e, n));
      for (float v : a) scale = std::max(scale, double(std::abs(v)));
    }
    std::printf("bf16: worst %.4g rad, native vs emulated %.4g rad, output scale %.3g rad\n", worst, paths, scale);
    EXPECT_LT(worst, 0.15 * scale);
    EXPECT_GT(worst, 0.0);  // bf16 really rounded something
    EXPECT_LT(paths, 0.03 * scale);
  }
}

TEST(EngineTest, ProfileTimesEveryLayer) {
  auto g = random_generator(small_net(true), 16);
  const InferenceModel m = fold_transteleop(g.net->config(), g.tensors, g.joint_map, g.info);
  const size_t layers = m.layers.size();
  InferenceEngine plain(m), profiled(m, {.profile = true});
  std::vector<float> a(22), b(22);
  const std::vector<float> x = random_input(96, 6);
  for (int f = 0; f < 3; ++f) {
    plain.run(x.data(), a.data());
    profiled.run(x.data(), b.data());
  }
  EXPECT_EQ(a, b);  // timing changes nothing
  EXPECT_TRUE(plain.layer_timings().empty());
  const std::vector<LayerTiming> t = profiled.layer_timings();
  ASSERT_EQ(t.size(), layers + 3);  // + the STN's pooling and sampling, the residual adds
  EXPECT_EQ(t[0].name, "stn.loc1");
  int winograd = 0;
  for (const LayerTiming& l : t) {
    EXPECT_GT(l.mean_ms, 0.0) << l.name;
    EXPECT_FALSE(l.kernel.empty()) << l.name;
    winograd += l.kernel.rfind("Winograd", 0) == 0;
  }
  EXPECT_EQ(winograd, 4);
  EXPECT_EQ(t.back().name, "residual adds");
}

TEST(EngineTest, RejectsBadThreadCounts) {
  auto g = random_generator(small_net(false), 15);
  const InferenceModel m = fold_transteleop(g.net->config(), g.tensors, g.joint_map, g.info);
  EXPECT_THROW(InferenceEngine(m, {.threads = 0}), Error);
}

}  // namespace
}  // namespace transteleop
