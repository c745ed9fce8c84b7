// `transteleop export` on real checkpoints of the trainer's models and `transteleop infer` on depth
// PNGs: the exported engine gives the trainer's eval-mode joints of the same checkpoint.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>

#include "cli/commands.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/thread_pool.h"
#include "nn/exec_context.h"
#include "render/depth_png.h"
#include "render/hand_crop.h"
#include "runtime/engine.h"
#include "runtime/model_file.h"
#include "train/data/batch.h"
#include "train/loop/checkpoint.h"
#include "train/loop/train_config.h"
#include "train/model/model.h"
#include "tests/core/temp_dir.h"

namespace transteleop {
namespace {

namespace fs = std::filesystem;

std::string model_yaml(const std::string& kind) {
  if (kind == "teachnet") return "model:\n  kind: teachnet\ntrain:\n  epochs: 1\n  batch_size: 4\n";
  return "model:\n  kind: " + kind +
         "\n  base_channels: 4\n  residual_blocks: 1\n  pose_width: 24\n  zr_width: 16\n"
         "  joint_hidden: [16, 8]\ntrain:\n  epochs: 1\n  batch_size: 4\n";
}

std::vector<float> crop_like_input(uint64_t seed);

// A checkpoint of `kind` with random weights and BatchNorm statistics of its own activations
// (training-mode forwards from zeroed running statistics, unbiased), the last layer at unit gain.
std::unique_ptr<Model> write_random_checkpoint(const std::string& kind, const std::string& path) {
  const std::string text = model_yaml(kind);
  const TrainConfig cfg = parse_train_config(text, "test config");
  std::unique_ptr<Model> m = make_model(cfg.model);
  Rng rng(7);
  m->init(&rng);
  for (const ParamRef& p : m->params()) {
    if (p.name.find("bn.") != std::string::npos)
      for (int64_t i = 0; i < p.value->size(); ++i) (*p.value)[i] += float(rng.normal(0, 0.2));
    if (p.name.find("joint.fc2.fc.weight") != std::string::npos)
      for (int64_t i = 0; i < p.value->size(); ++i)
        (*p.value)[i] = float(rng.normal(0, 1 / std::sqrt(double(p.value->dim(1)))));
  }
  for (const ParamRef& b : m->buffers()) b.value->zero();
  if (kind == "transteleop" || kind == "ganteleop") {
    ThreadPool pool(1);
    ExecContext ctx(&pool);
    ctx.training = true;
    const int steps = 12;
    for (int step = 0; step < steps; ++step) {
      Batch batch;
      batch.human.resize({4, 1, 96, 96});
      for (int n = 0; n < 4; ++n) {
        const std::vector<float> x = crop_like_input(100 + step * 4 + n);
        std::copy(x.begin(), x.end(), batch.human.data() + n * 96 * 96);
      }
      batch.robot.copy_from(batch.human);
      m->predict_joints(ctx, batch);
    }
    const float unbias = float(1 / (1 - std::pow(0.9, steps)));
    for (const ParamRef& b : m->buffers())
      for (int64_t i = 0; i < b.value->size(); ++i) (*b.value)[i] *= unbias;
  }
  CheckpointMeta meta;
  meta.model_kind = m->kind();
  meta.config_text = text;
  meta.rng_state = "1";
  write_checkpoint(path, meta, *m);
  return m;
}

int run(int (*command)(int, char**), std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return command(int(argv.size()), argv.data());
}

std::vector<float> crop_like_input(uint64_t seed) {
  Rng rng(seed);
  std::vector<float> x(96 * 96, 1.f);
  for (int i = 20; i < 80; ++i)
    for (int j = 25; j < 70; ++j) x[size_t(i) * 96 + j] = float(rng.uniform(-0.9, 0.3));
  return x;
}

class ExportTest : public ::testing::TestWithParam<const char*> {};

TEST_P(ExportTest, EngineGivesTheTrainersEvalJointsOfTheCheckpoint) {
  const std::string kind = GetParam();
  const TempDir tmp(kind);
  const fs::path dir = tmp.path();
  const std::string ckpt = (dir / "last.ckpt").string(), ttm = (dir / "model.ttm").string();
  std::unique_ptr<Model> model = write_random_checkpoint(kind, ckpt);
  ASSERT_EQ(run(run_export_command, {ckpt, "--out", ttm}), 0);
  InferenceEngine engine(read_model_file(ttm));
  EXPECT_EQ(engine.model().info.model_kind, kind);

  ThreadPool pool(1);
  ExecContext ctx(&pool);
  ctx.training = false;
  for (uint64_t s = 0; s < 3; ++s) {
    const std::vector<float> x = crop_like_input(s);
    Batch batch;
    batch.human.resize({1, 1, 96, 96});
    std::copy(x.begin(), x.end(), batch.human.data());
    batch.robot.copy_from(batch.human);
    const Tensor& want = model->predict_joints(ctx, batch);
    std::vector<float> got(22);
    engine.run(x.data(), got.data());
    double worst = 0, scale = 0;
    for (int j = 0; j < 22; ++j) {
      worst = std::max(worst, std::abs(double(got[size_t(j)]) - want[j]));
      scale = std::max(scale, std::abs(double(want[j])));
    }
    EXPECT_LT(worst, 1e-4) << "input " << s;
    EXPECT_GT(scale, 0.1);
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, ExportTest, ::testing::Values("transteleop", "ganteleop"));

TEST(ExportCommandTest, RefusesModelsWithoutTheGeneratorsPath) {
  const TempDir tmp;
  const fs::path dir = tmp.path();
  for (const char* kind : {"robotonly", "teachnet"}) {
    const std::string ckpt = (dir / (std::string(kind) + ".ckpt")).string();
    write_random_checkpoint(kind, ckpt);
    try {
      run(run_export_command, {ckpt, "--out", (dir / "m.ttm").string()});
      ADD_FAILURE() << kind;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("is a ") + kind + " model"), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(dir / "m.ttm"));
}

// infer: a depth PNG with a hand-sized blob is cropped and run; its JSON line has every joint and
// a latency; --save-input writes the exact network input, which run on the engine gives the same
// joints; a frame without a hand is reported, not fatal.
TEST(InferCommandTest, JsonLinesAndSavedInputs) {
  const TempDir tmp;
  const fs::path dir = tmp.path();
  fs::create_directories(dir / "frames");
  const std::string ckpt = (dir / "last.ckpt").string(), ttm = (dir / "model.ttm").string();
  write_random_checkpoint("transteleop", ckpt);
  ASSERT_EQ(run(run_export_command, {ckpt, "--out", ttm, "--precision", "bf16"}), 0);
  cv::Mat_<uint16_t> depth(480, 640, uint16_t(0));
  for (int y = 150; y < 330; ++y)
    for (int x = 260; x < 380; ++x) depth(y, x) = uint16_t(300 + (x - 260) / 4);
  write_depth_png_u16((dir / "frames" / "a.png").string(), depth);
  write_depth_png_u16((dir / "frames" / "b_empty.png").string(), cv::Mat_<uint16_t>(480, 640, uint16_t(0)));

  const std::string cmd = std::string(TT_CLI_BINARY) + " infer --model " + ttm + " --input " +
                          (dir / "frames").string() + " --json --save-input " + (dir / "inputs").string() +
                          " 2>/dev/null";
  std::FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[4096];
  while (size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  EXPECT_EQ(pclose(pipe), 0) << out;
  const size_t nl = out.find('\n');
  ASSERT_NE(nl, std::string::npos) << out;
  const std::string first = out.substr(0, nl), second = out.substr(nl + 1);
  EXPECT_EQ(first.rfind("{\"input\": \"" + (dir / "frames" / "a.png").string() + "\", \"joints_rad\": {\"rh_FFJ4\": ", 0), 0u)
      << first;
  EXPECT_NE(first.find("\"rh_THJ1\": "), std::string::npos);
  EXPECT_NE(first.find("\"latency_ms\": "), std::string::npos);
  EXPECT_NE(second.find("\"error\": \"no hand"), std::string::npos) << second;

  // The saved input, run on the engine, gives the printed joints.
  const fs::path saved = dir / "inputs" / "a.f32";
  ASSERT_EQ(fs::file_size(saved), 96u * 96u * 4u);
  std::vector<float> x(96 * 96);
  std::FILE* f = std::fopen(saved.c_str(), "rb");
  ASSERT_EQ(std::fread(x.data(), 4, x.size(), f), x.size());
  std::fclose(f);
  InferenceEngine engine(read_model_file(ttm));
  std::vector<float> joints(22);
  engine.run(x.data(), joints.data());
  char ffj4[64];
  std::snprintf(ffj4, sizeof ffj4, "\"rh_FFJ4\": %.6f", joints[0]);
  EXPECT_NE(first.find(ffj4), std::string::npos) << first << " vs " << ffj4;
  // And it is the crop of the frame with the model's options.
  const CropResult c = crop_hand(read_depth_png_u16((dir / "frames" / "a.png").string()), engine.model().info.crop);
  ASSERT_TRUE(c.found);
  EXPECT_EQ(std::memcmp(c.image.ptr<float>(0), x.data(), x.size() * 4), 0);

  // --profile: a line per layer after the summary, each naming its kernel.
  const std::string pcmd = std::string(TT_CLI_BINARY) + " infer --model " + ttm + " --input " +
                           (dir / "frames" / "a.png").string() + " --profile 2>&1";
  std::FILE* ppipe = popen(pcmd.c_str(), "r");
  ASSERT_NE(ppipe, nullptr);
  std::string prof;
  while (size_t n = std::fread(buf, 1, sizeof buf, ppipe)) prof.append(buf, n);
  EXPECT_EQ(pclose(ppipe), 0) << prof;
  EXPECT_NE(prof.find("per layer, mean ms a frame"), std::string::npos) << prof;
  EXPECT_NE(prof.find("enc.res0.branch1"), std::string::npos) << prof;
  EXPECT_NE(prof.find("Winograd F(2x2,3x3) bf16"), std::string::npos) << prof;  // a bf16 model
  EXPECT_NE(prof.find("gemv bf16"), std::string::npos) << prof;
}

}  // namespace
}  // namespace transteleop
