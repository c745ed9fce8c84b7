// Every shipped training config (configs/train/*.yaml) is read by the reader `transteleop train`
// uses, and the two runs built on the compact Transteleop (demo.yaml, transteleop_compact_20k.yaml)
// hold what their comments and docs/results/compact_20k.md say. Also: every folder under configs/
// is one that a config test reads in full.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "core/error.h"
#include "tests/core/shipped_configs.h"
#include "train/loop/train_config.h"

namespace transteleop {
namespace {

using testing::shipped_configs;

TrainConfig load(const std::string& name) {
  return read_train_config((testing::shipped_configs_dir() / "train" / name).string());
}

TEST(ShippedTrainConfigs, EveryOneReads) {
  for (const std::string& path : shipped_configs("train")) {
    SCOPED_TRACE(path);
    try {
      const TrainConfig c = read_train_config(path);
      EXPECT_FALSE(c.text.empty());
      EXPECT_GT(c.loop.epochs, 0);
      EXPECT_GT(c.loop.batch_size, 0);
      EXPECT_GT(c.model.optimizer.lr(), 0.0);
      EXPECT_GT(c.model.optimizer.step_epochs, 0);
    } catch (const Error& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

// Model, loss and optimizer betas: the defaults of transteleop_compact.yaml.
void expect_compact_transteleop(const ModelConfig& c) {
  const ModelConfig compact = load("transteleop_compact.yaml").model;
  EXPECT_EQ(c.kind, ModelKind::kTransteleop);
  EXPECT_EQ(c.net.variant, TransteleopVariant::kCompact);
  EXPECT_TRUE(c.net.use_stn);
  EXPECT_EQ(c.net.base_channels, compact.net.base_channels);
  EXPECT_EQ(c.net.residual_blocks, compact.net.residual_blocks);
  EXPECT_EQ(c.net.pose_width, compact.net.pose_width);
  EXPECT_EQ(c.net.zr_width, compact.net.zr_width);
  EXPECT_EQ(c.net.joint_hidden, compact.net.joint_hidden);
  EXPECT_EQ(c.net.dropout, compact.net.dropout);
  EXPECT_EQ(c.joint_output, compact.joint_output);
  EXPECT_EQ(c.loss.recon_weight, compact.loss.recon_weight);
  EXPECT_EQ(c.loss.joint_weight, compact.loss.joint_weight);
  EXPECT_EQ(c.loss.recon_norm, compact.loss.recon_norm);
  EXPECT_EQ(c.optimizer.type, OptimizerType::kAdam);
  EXPECT_EQ(c.optimizer.adam.beta1, compact.optimizer.adam.beta1);
  EXPECT_EQ(c.optimizer.adam.beta2, compact.optimizer.adam.beta2);
  EXPECT_EQ(c.optimizer.adam.lr, compact.optimizer.adam.lr);
}

// The README's main job: a few minutes of the compact Transteleop, checkpoints every 100 steps.
TEST(ShippedTrainConfigs, DemoIsAShortCompactRun) {
  const TrainConfig c = load("demo.yaml");
  expect_compact_transteleop(c.model);
  EXPECT_EQ(c.loop.max_minutes, 5.0);
  EXPECT_EQ(c.loop.checkpoint_every_steps, 100);
  EXPECT_EQ(c.loop.batch_size, 32);
  EXPECT_EQ(c.loop.seed, 1u);
  EXPECT_EQ(c.loop.threads, 0);
  EXPECT_EQ(c.data.ram_budget_gb, 4.0);
  EXPECT_TRUE(c.data.augment.depth_jitter);
  EXPECT_FALSE(c.data.augment.rotation);
}

// docs/results/compact_20k.md: 5 epochs of 32-pair batches, lr quartered every 2 epochs, a
// budget in steps, not minutes.
TEST(ShippedTrainConfigs, Compact20kIsAFixedBudgetCompactRun) {
  const TrainConfig c = load("transteleop_compact_20k.yaml");
  expect_compact_transteleop(c.model);
  EXPECT_EQ(c.loop.epochs, 5);
  EXPECT_EQ(c.loop.batch_size, 32);
  EXPECT_EQ(c.loop.max_minutes, 0.0);
  EXPECT_EQ(c.loop.checkpoint_every_steps, 100);
  const StepLr lr = c.model.optimizer.schedule();
  EXPECT_DOUBLE_EQ(lr.lr(0), 0.002);
  EXPECT_DOUBLE_EQ(lr.lr(1), 0.002);
  EXPECT_DOUBLE_EQ(lr.lr(2), 0.0005);
  EXPECT_DOUBLE_EQ(lr.lr(4), 0.000125);
  EXPECT_TRUE(c.data.augment.depth_jitter);
  EXPECT_FALSE(c.data.augment.rotation);
}

// A new folder under configs/ needs a test that reads every file in it (with shipped_configs());
// list it here once it has one.
TEST(ShippedConfigs, EveryFolderIsReadByATest) {
  const std::set<std::string> read = {
      "render",             // tests/render/configs_test.cc
      "dataset", "robots",  // tests/dataset/configs_test.cc
      "train",              // this file
      "ablation",           // tests/eval/ablation_test.cc
      "runtime",            // tests/runtime/hand_pipeline_test.cc
  };
  int folders = 0;
  for (const auto& entry : std::filesystem::directory_iterator(testing::shipped_configs_dir())) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(entry.is_directory()) << entry.path() << ": configs/ holds only folders";
    EXPECT_EQ(read.count(name), 1u) << "configs/" << name << "/ is read by no config test";
    ++folders;
  }
  EXPECT_EQ(folders, int(read.size()));
}

}  // namespace
}  // namespace transteleop
