#include "train/loop/run_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/core/temp_dir.h"
#include "train/loop/run_curve.h"

namespace transteleop {
namespace {

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(RunLogTest, ANewLossTermAddsAColumnWithNanInTheEarlierRows) {
  const TempDir dir;
  RunLog log;
  log.add_step(1, 0, 0, 0.01, {"total", "joint"}, {0.5, 0.25});
  log.add_step(2, 0, 1, 0.01, {"total", "d_real"}, {0.375, 2});
  log.write_steps(dir.path());
  EXPECT_EQ(read_text(dir / "steps.csv"),
            "global_step,epoch,step,lr,total,joint,d_real\n"
            "1,0,0,0.01,0.5,0.25,nan\n"
            "2,0,1,0.01,0.375,nan,2\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "steps.csv.partial"));
}

TEST(RunLogTest, EpochMeanIsOverTheStepsOfThatEpoch) {
  RunLog log;
  log.add_step(1, 0, 0, 0.01, {"total"}, {1.0});
  log.add_step(2, 0, 1, 0.01, {"total"}, {2.0});
  log.add_step(3, 1, 0, 0.01, {"total"}, {4.0});
  EXPECT_EQ(log.epoch_mean(0, "total"), 1.5);
  EXPECT_EQ(log.epoch_mean(1, "total"), 4.0);
  EXPECT_TRUE(std::isnan(log.epoch_mean(2, "total")));
}

// A resume from a checkpoint after step 3 (in epoch 1) drops the rows of steps 4 and 5 and the
// row of epoch 1, keeps the rest as written (9 digits), and goes on with the same columns.
TEST(RunLogTest, ResumeDropsTheRowsAfterTheCheckpoint) {
  const TempDir dir;
  RunLog log;
  for (int64_t s = 1; s <= 5; ++s)
    log.add_step(s, (s - 1) / 2, (s - 1) % 2, 0.01, {"total"}, {1.0 / 3 + double(s)});
  log.add_epoch({0, 2, 0.01, 1.5, 0.25, 0.5, 10});
  log.add_epoch({1, 4, 0.01, 3.5, 0.125, 0.75, 20});
  log.write_steps(dir.path());
  log.write_epochs(dir.path());
  const RunLog resumed = RunLog::resume(dir.path(), 3, 1);
  ASSERT_EQ(resumed.steps().size(), 3u);
  EXPECT_EQ(resumed.steps().back()[0], 3);
  EXPECT_EQ(resumed.steps().back()[4], 3.33333333);
  ASSERT_EQ(resumed.epochs().size(), 1u);
  EXPECT_EQ(resumed.epochs()[0][4], 0.25);
  EXPECT_EQ(resumed.epoch_mean(1, "total"), 3.33333333);
  EXPECT_EQ(resumed.step_header(), log.step_header());
  // Nothing in the run directory: fresh logs with the standard headers.
  const TempDir empty;
  const RunLog fresh = RunLog::resume(empty.path(), 3, 1);
  EXPECT_TRUE(fresh.empty());
  EXPECT_EQ(fresh.step_header(), RunLog().step_header());
}

TEST(RunCurveTest, CentredMovingMeanCutsTheWindowAtTheEndsAndSkipsNan) {
  const std::vector<double> y{1, 2, NAN, 4, 8};
  EXPECT_EQ(centred_moving_mean(y, 0)[1], 2);
  EXPECT_TRUE(std::isnan(centred_moving_mean(y, 0)[2]));
  const std::vector<double> m = centred_moving_mean(y, 1);
  ASSERT_EQ(m.size(), 5u);
  EXPECT_EQ(m[0], 1.5);  // (1 + 2) / 2
  EXPECT_EQ(m[1], 1.5);  // (1 + 2) / 2, NaN skipped
  EXPECT_EQ(m[2], 3);    // (2 + 4) / 2
  EXPECT_EQ(m[3], 6);    // (4 + 8) / 2
  EXPECT_EQ(m[4], 6);
  EXPECT_TRUE(centred_moving_mean({}, 3).empty());
}

}  // namespace
}  // namespace transteleop
