#include "train/loop/checkpoint.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/config_reader.h"
#include "tests/train/loop/loop_test_util.h"
#include "train/loop/train_config.h"

namespace transteleop {
namespace {

using testing::fresh_data_test_dir;
using testing::read_bytes;
using testing::tiny_train_config;

std::unique_ptr<Model> tiny_model(int pose_width = 32, uint64_t seed = 5) {
  const TrainConfig c = parse_train_config(tiny_train_config(3, "", "", pose_width), "test config");
  auto m = make_model(c.model);
  Rng rng(seed);
  m->init(&rng);
  return m;
}

CheckpointMeta some_meta(Model& m) {
  CheckpointMeta meta;
  meta.model_kind = m.kind();
  meta.config_text = "model: {kind: transteleop}\n# with\nnewlines\n";
  meta.data_fingerprint = "0123456789abcdef";
  meta.epoch = 2;
  meta.step_in_epoch = 3;
  meta.global_step = 11;
  meta.rng_state = "1 2 3";
  meta.best_val_error_rad = 0.25;
  meta.best_epoch = 1;
  return meta;
}

void expect_same_tensors(Model& a, Model& b) {
  auto pa = a.params(), pb = b.params();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t k = 0; k < pa.size(); ++k) {
    ASSERT_EQ(pa[k].value->shape(), pb[k].value->shape()) << pa[k].name;
    for (int64_t i = 0; i < pa[k].value->size(); ++i)
      ASSERT_EQ((*pa[k].value)[i], (*pb[k].value)[i]) << pa[k].name << " [" << i << "]";
  }
}

TEST(CheckpointTest, RoundTripRestoresWeightsOptimizerAndMeta) {
  const std::string dir = fresh_data_test_dir("ckpt_roundtrip");
  auto a = tiny_model(32, 5);
  // Non-trivial optimizer state: moments and a step count.
  for (auto* opt : a->optimizers()) {
    for (auto& s : opt->state()) s.tensor->fill(0.125f);
    opt->set_steps(7);
    opt->set_lr(0.0003);
  }
  const std::string path = dir + "/a.ckpt";
  write_checkpoint(path, some_meta(*a), *a);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  auto b = tiny_model(32, 6);  // other initial weights
  const CheckpointMeta meta = load_checkpoint(path, *b);
  expect_same_tensors(*a, *b);
  EXPECT_EQ(meta.config_text, some_meta(*a).config_text);
  EXPECT_EQ(meta.epoch, 2);
  EXPECT_EQ(meta.step_in_epoch, 3);
  EXPECT_EQ(meta.global_step, 11);
  EXPECT_EQ(meta.rng_state, "1 2 3");
  EXPECT_EQ(meta.best_val_error_rad, 0.25);
  for (auto* opt : b->optimizers()) {
    EXPECT_EQ(opt->steps(), 7);
    EXPECT_EQ(opt->lr(), 0.0003);
    for (auto& s : opt->state()) EXPECT_EQ((*s.tensor)[0], 0.125f) << s.name;
  }
  EXPECT_EQ(read_checkpoint_meta(path).data_fingerprint, "0123456789abcdef");
}

TEST(CheckpointTest, AFlippedByteIsDetectedAndTheModelIsUnchanged) {
  const std::string dir = fresh_data_test_dir("ckpt_corrupt");
  auto a = tiny_model(32, 5);
  const std::string path = dir + "/a.ckpt";
  write_checkpoint(path, some_meta(*a), *a);
  testing::flip_middle_bytes(path, 1);
  auto b = tiny_model(32, 6), b_copy = tiny_model(32, 6);
  try {
    load_checkpoint(path, *b);
    FAIL() << "a corrupt checkpoint loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  expect_same_tensors(*b, *b_copy);
}

TEST(CheckpointTest, TruncatedMissingAndForeignFilesAreRejected) {
  const std::string dir = fresh_data_test_dir("ckpt_truncated");
  auto a = tiny_model();
  const std::string path = dir + "/a.ckpt";
  write_checkpoint(path, some_meta(*a), *a);
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  EXPECT_THROW(load_checkpoint(path, *a), Error);
  EXPECT_THROW(read_checkpoint_meta(dir + "/missing.ckpt"), Error);
  testing::write_file(dir + "/text.ckpt", "this is not a checkpoint, but it is long enough\n");
  try {
    read_checkpoint_meta(dir + "/text.ckpt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a transteleop checkpoint"), std::string::npos) << e.what();
  }
}

TEST(CheckpointTest, ACheckpointOfAnotherStructureNamesTheFirstDifference) {
  const std::string dir = fresh_data_test_dir("ckpt_structure");
  auto a = tiny_model();
  const std::string path = dir + "/a.ckpt";
  write_checkpoint(path, some_meta(*a), *a);
  auto wider = tiny_model(48), wider_copy = tiny_model(48);
  try {
    load_checkpoint(path, *wider);
    FAIL() << "a checkpoint of another structure loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shape"), std::string::npos) << e.what();
  }
  expect_same_tensors(*wider, *wider_copy);
}

}  // namespace
}  // namespace transteleop
