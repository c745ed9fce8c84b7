// eval/ scores any shards: here a tiny trained model on shards imported from a BigHand-layout
// recording (rendered depth PNGs and a label file), as a lab would score its own frames.
#include <gtest/gtest.h>

#include <cmath>

#include "dataset/bighand_import.h"
#include "eval/run_evaluation.h"
#include "tests/dataset/bighand_layout.h"
#include "tests/dataset/quiet_run.h"
#include "tests/train/loop/loop_test_util.h"
#include "train/loop/trainer.h"

namespace transteleop {
namespace {

TEST(ImportedDataTest, ARunIsScoredOnImportedBigHandFrames) {
  const std::string data = testing::tiny_dataset("eval_imported_train");
  const std::string run = data + "_run";
  TrainRunOptions t;
  t.config_path = testing::write_file(data + "_cfg/config.yaml", testing::tiny_train_config(1));
  t.data_dir = data;
  t.run_dir = run;
  t.out = nullptr;
  ASSERT_TRUE(run_training(t).finished);

  const std::string dir = testing::fresh_test_dir("eval_imported");
  const testing::BigHandLayout layout = testing::make_bighand_layout(dir, 5);  // + empty + degenerate
  const BigHandImportConfig config = parse_bighand_import_config(
      testing::bighand_import_config_text(7, "{fractions: {train: 0, val: 0, test: 1}}"),
      "import.yaml", dir);
  const RunReport report =
      import_bighand(config, layout.labels, layout.depth_dir, dir + "/shards", testing::quiet({0, 1}, 1));
  ASSERT_EQ(report.pairs_written, 5);

  RunEvaluationOptions o;
  o.run = run;
  o.data_dir = dir + "/shards";
  o.split = "test";
  o.threads = 1;
  o.gallery_frames = 2;
  o.log = nullptr;
  const RunEvaluation e = evaluate_run(o);
  EXPECT_EQ(e.metrics.frames, 5);
  const Metric* mae = e.metrics.find("mean_abs_joint_error_17_rad");
  ASSERT_NE(mae, nullptr);
  EXPECT_TRUE(std::isfinite(mae->value));
  EXPECT_GT(mae->value, 0);
  EXPECT_LE(mae->lo, mae->value);
  EXPECT_GE(mae->hi, mae->value);
  EXPECT_FALSE(e.gallery_png.empty());  // the tiny Transteleop has a decoder
}

}  // namespace
}  // namespace transteleop
