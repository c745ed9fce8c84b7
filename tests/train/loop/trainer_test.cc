#include "train/loop/trainer.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <thread>

#include "tests/core/error_text.h"
#include "tests/train/loop/loop_test_util.h"
#include "train/loop/checkpoint.h"
#include "train/loop/train_config.h"

namespace transteleop {
namespace {

namespace fs = std::filesystem;
using testing::read_bytes;
using testing::tiny_dataset;
using testing::error_of;
using testing::tiny_train_config;
using testing::write_file;

struct RunSetup {
  std::string dir, data, config;
};

RunSetup make_setup(const std::string& name, int epochs = 3, const std::string& extra_train = "",
                 int pose_width = 32) {
  RunSetup s;
  s.data = tiny_dataset(name);
  s.dir = s.data + "_runs";
  fs::remove_all(s.dir);
  s.config = write_file(s.dir + "/config.yaml", tiny_train_config(epochs, extra_train, "", pose_width));
  return s;
}

TrainRunResult train(const RunSetup& s, const std::string& run, bool resume, int64_t max_steps = -1) {
  TrainRunOptions o;
  o.config_path = s.config;
  o.data_dir = s.data;
  o.run_dir = s.dir + "/" + run;
  o.resume = resume;
  o.max_steps = max_steps;
  o.out = nullptr;
  return run_training(o);
}

TEST(TrainerTest, WritesLogsCurveAndCheckpointsAndTheLossFalls) {
  const RunSetup s = make_setup("trainer_logs", 4);
  const TrainRunResult r = train(s, "run", false);
  EXPECT_TRUE(r.finished);
  EXPECT_EQ(r.global_step, 16);  // 4 epochs of 16 pairs in batches of 4
  EXPECT_EQ(r.epochs_completed, 4);
  EXPECT_TRUE(std::isfinite(r.last_val_error_rad));
  for (const char* f : {"config.yaml", "steps.csv", "log.csv", "loss_curve.png", "last.ckpt", "best.ckpt"})
    EXPECT_TRUE(fs::exists(s.dir + "/run/" + f)) << f;
  // log.csv: a header and one row per epoch; the epoch-mean training loss falls.
  std::ifstream log(s.dir + "/run/log.csv");
  std::string header, line;
  std::getline(log, header);
  EXPECT_NE(header.find("val_mean_error_rad"), std::string::npos);
  std::vector<double> totals;
  while (std::getline(log, line)) {
    std::stringstream ls(line);
    std::string c;
    for (int k = 0; k < 4 && std::getline(ls, c, ','); ++k)
      if (k == 3) totals.push_back(std::stod(c));
  }
  ASSERT_EQ(totals.size(), 4u);
  EXPECT_LT(totals.back(), totals.front());
  const CheckpointMeta meta = read_checkpoint_meta(s.dir + "/run/last.ckpt");
  EXPECT_EQ(meta.epoch, 4);
  EXPECT_EQ(meta.step_in_epoch, 0);
  EXPECT_EQ(meta.global_step, 16);
  EXPECT_EQ(meta.model_kind, "transteleop");
}

// The test: 2N steps straight, and N steps, a stop, N more after --resume, give the same
// weights (here: byte-identical checkpoints, optimizer state and RNG included). N = 6 crosses an
// epoch end (4 steps an epoch) on both sides.
TEST(TrainerTest, ResumeContinuesExactly) {
  const RunSetup s = make_setup("trainer_resume");
  train(s, "straight", false, 12);
  const TrainRunResult first = train(s, "resumed", false, 6);
  EXPECT_FALSE(first.finished);
  EXPECT_EQ(read_checkpoint_meta(s.dir + "/resumed/last.ckpt").step_in_epoch, 2);
  const TrainRunResult second = train(s, "resumed", true, 12);
  EXPECT_EQ(second.global_step, 12);
  EXPECT_EQ(read_bytes(s.dir + "/straight/last.ckpt"), read_bytes(s.dir + "/resumed/last.ckpt"));
  EXPECT_EQ(read_bytes(s.dir + "/straight/steps.csv"), read_bytes(s.dir + "/resumed/steps.csv"));
  EXPECT_EQ(read_bytes(s.dir + "/straight/best.ckpt"), read_bytes(s.dir + "/resumed/best.ckpt"));
}

TEST(TrainerTest, AnExistingRunNeedsResumeAndAMissingOneCannotResume) {
  const RunSetup s = make_setup("trainer_exists", 1);
  train(s, "run", false, 1);
  const std::string before = read_bytes(s.dir + "/run/last.ckpt");
  EXPECT_NE(error_of([&] { train(s, "run", false); }).find("pass --resume"), std::string::npos);
  EXPECT_EQ(read_bytes(s.dir + "/run/last.ckpt"), before);
  EXPECT_NE(error_of([&] { train(s, "nothing_here", true); }).find("has no checkpoint"), std::string::npos);
}

TEST(TrainerTest, ResumingWithAnotherModelOrACorruptCheckpointFailsAndOverwritesNothing) {
  RunSetup s = make_setup("trainer_mismatch", 2);
  train(s, "run", false, 2);
  const std::string ckpt = s.dir + "/run/last.ckpt";
  const std::string before = read_bytes(ckpt), steps_before = read_bytes(s.dir + "/run/steps.csv");
  // Another structure (wider embedding).
  RunSetup other = s;
  other.config = write_file(s.dir + "/wider.yaml", tiny_train_config(2, "", "", 48));
  const std::string e1 = error_of([&] { train(other, "run", true); });
  EXPECT_NE(e1.find("shape"), std::string::npos) << e1;
  EXPECT_NE(e1.find(ckpt), std::string::npos) << e1;
  // Another kind.
  other.config = write_file(s.dir + "/robotonly.yaml",
                            "model: {kind: robotonly, base_channels: 4, residual_blocks: 1, pose_width: 32,"
                            " zr_width: 32, joint_hidden: [32, 16]}\ntrain: {batch_size: 4, threads: 1}\n");
  const std::string e2 = error_of([&] { train(other, "run", true); });
  EXPECT_NE(e2.find("robotonly"), std::string::npos) << e2;
  EXPECT_EQ(read_bytes(ckpt), before);
  // A damaged checkpoint.
  std::string damaged = before;
  damaged[damaged.size() / 2] ^= 0x10;
  write_file(ckpt, damaged);
  const std::string e3 = error_of([&] { train(s, "run", true); });
  EXPECT_NE(e3.find("corrupt"), std::string::npos) << e3;
  EXPECT_EQ(read_bytes(ckpt), damaged);
  EXPECT_EQ(read_bytes(s.dir + "/run/steps.csv"), steps_before);
}

TEST(TrainerTest, ResumingOnOtherDataIsRefused) {
  RunSetup s = make_setup("trainer_otherdata", 2);
  train(s, "run", false, 2);
  RunSetup other = s;
  other.data = testing::fresh_data_test_dir("trainer_otherdata_2");
  testing::write_test_dataset(other.data, {{"train", 12}, {"val", 8}});
  const std::string e = error_of([&] { train(other, "run", true); });
  EXPECT_NE(e.find("other data"), std::string::npos) << e;
}

TEST(TrainerTest, AStopRequestEndsAfterTheStepWithACheckpoint) {
  const RunSetup s = make_setup("trainer_stop", 3);
  std::atomic<bool> stop{true};
  TrainRunOptions o;
  o.config_path = s.config;
  o.data_dir = s.data;
  o.run_dir = s.dir + "/run";
  o.stop = &stop;
  o.out = nullptr;
  const TrainRunResult r = run_training(o);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.global_step, 1);
  EXPECT_EQ(read_checkpoint_meta(s.dir + "/run/last.ckpt").global_step, 1);
}

TEST(TrainerTest, BadConfigsNameTheFileAndKey) {
  const RunSetup s = make_setup("trainer_badconfig", 1);
  RunSetup bad = s;
  bad.config = write_file(s.dir + "/bad.yaml", tiny_train_config(1, "  epochz: 3\n"));
  const std::string e = error_of([&] { train(bad, "run", false); });
  EXPECT_NE(e.find("epochz"), std::string::npos) << e;
  EXPECT_NE(e.find("epochs"), std::string::npos) << e;  // the closest valid key
  EXPECT_NE(e.find("bad.yaml"), std::string::npos) << e;
  bad.config = write_file(s.dir + "/bad2.yaml", tiny_train_config(1, "  max_minutes: -2\n"));
  const std::string e2 = error_of([&] { train(bad, "run", false); });
  EXPECT_NE(e2.find("max_minutes"), std::string::npos) << e2;
  EXPECT_NE(e2.find("-2"), std::string::npos) << e2;
  EXPECT_FALSE(fs::exists(s.dir + "/run"));
}

TEST(TrainerTest, KernelSwitchesAreReadFromTheTrainSection) {
  const RunSetup s = make_setup("trainer_switches", 1);
  EXPECT_TRUE(read_train_config(s.config).loop.winograd);  // the default
  EXPECT_FALSE(read_train_config(s.config).loop.bf16);
  const std::string direct =
      write_file(s.dir + "/direct.yaml", tiny_train_config(1, "  winograd: false\n  bf16: true\n"));
  EXPECT_FALSE(read_train_config(direct).loop.winograd);
  EXPECT_TRUE(read_train_config(direct).loop.bf16);
}

// The CLI, killed with SIGKILL at an arbitrary moment after its first checkpoint, resumes from the
// last checkpoint it wrote and ends with the same weights as a run that was never killed; SIGINT
// stops it after the current step with exit code 130.
int run_cli(const std::vector<std::string>& args, pid_t* pid_out = nullptr) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    static const std::string bin = TT_CLI_BINARY;
    argv.push_back(const_cast<char*>(bin.c_str()));
    for (auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  if (pid_out) {
    *pid_out = pid;
    return 0;
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

bool wait_for_step(const std::string& ckpt, int64_t step, pid_t pid) {
  for (int i = 0; i < 6000; ++i) {
    if (fs::exists(ckpt)) {
      try {
        if (read_checkpoint_meta(ckpt).global_step >= step) return true;
      } catch (const Error&) {
      }
    }
    int status;
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST(TrainerCliTest, KilledAndResumedEqualsStraight) {
  const RunSetup s = make_setup("trainer_kill", 3, "  checkpoint_every_steps: 1\n");
  const auto args = [&](const std::string& run) {
    return std::vector<std::string>{"train", "--config", s.config, "--data", s.data, "--out", s.dir + "/" + run};
  };
  ASSERT_EQ(run_cli(args("straight")), 0);
  pid_t pid;
  run_cli(args("killed"), &pid);
  ASSERT_TRUE(wait_for_step(s.dir + "/killed/last.ckpt", 3, pid)) << "no checkpoint at step 3";
  ::kill(pid, SIGKILL);
  wait_exit(pid);
  const int64_t at = read_checkpoint_meta(s.dir + "/killed/last.ckpt").global_step;
  EXPECT_LT(at, 12) << "the run finished before it was killed; the test proves nothing";
  auto resume = args("killed");
  resume.push_back("--resume");
  ASSERT_EQ(run_cli(resume), 0);
  EXPECT_EQ(read_bytes(s.dir + "/straight/last.ckpt"), read_bytes(s.dir + "/killed/last.ckpt"))
      << "killed at step " << at;
}

TEST(TrainerCliTest, CtrlCStopsAfterTheStepWithACheckpoint) {
  // (10000 epochs of 4 steps: far more than the run gets through before the signal, however the
  // two processes are scheduled; with 50 epochs a loaded machine let it finish first.)
  const RunSetup s = make_setup("trainer_sigint", 10000);
  pid_t pid;
  run_cli({"train", "--config", s.config, "--data", s.data, "--out", s.dir + "/run", "--max-steps", "0"}, &pid);
  // Wait until it trains (the first epoch end writes a checkpoint), then Ctrl-C.
  ASSERT_TRUE(wait_for_step(s.dir + "/run/last.ckpt", 4, pid));
  ::kill(pid, SIGINT);
  EXPECT_EQ(wait_exit(pid), 130);
  const CheckpointMeta meta = read_checkpoint_meta(s.dir + "/run/last.ckpt");
  EXPECT_GE(meta.global_step, 4);
  EXPECT_LT(meta.global_step, 10000 * 4) << "the run finished instead of stopping";
}

}  // namespace
}  // namespace transteleop

namespace transteleop {
namespace {

// mpirun -np 2 against one process, the same global batch, one step at a time from the same
// state: equal up to float summation order. Two steps: the first from the seeded initialisation
// (each rank initialises itself), the second resumed from the single process's checkpoint (the
// ranks load it, and SGD's momentum state with it). A multi-step free run is not compared: the
// STN's bilinear sampling across the depth edges amplifies last-bit differences step by step
// (measured: 1e-8 parameter differences after step 1 -> 3e-3 of the update by step 2, while
// from the same state the step agrees to 2e-5), so it would test the dynamics, not the ranks.
// SGD with a small step keeps the comparison about the gradients (Adam's first step divides
// each gradient by its own magnitude, which turns rounding noise of near-zero gradients into
// full-size steps).
TEST(TrainerMpiTest, TwoRanksMatchOneProcess) {
  ASSERT_EQ(std::system("command -v mpirun > /dev/null 2>&1"), 0)
      << "mpirun not found (OpenMPI: scripts/setup.sh installs openmpi-bin)";
  const RunSetup s = make_setup("trainer_mpi", 3, "  checkpoint_every_steps: 1\n");
  const std::string config = write_file(
      s.dir + "/sgd.yaml", tiny_train_config(3) + "optimizer: {type: sgd, lr: 0.001, momentum: 0.9}\n");
  auto common = [&](int steps, const std::string& out, bool resume) {
    return std::string(" train --config ") + config + " --data " + s.data + " --threads 1 --max-steps " +
           std::to_string(steps) + (resume ? " --resume" : "") + " --out " + s.dir + "/" + out;
  };
  auto one_process = [&](int steps, const std::string& out, bool resume) {
    ASSERT_EQ(std::system((std::string(TT_CLI_BINARY) + common(steps, out, resume) + " > /dev/null 2>&1").c_str()), 0)
        << out;
  };
  // Under ASan, LeakSanitizer would report OpenMPI's process-lifetime allocations, whose stacks
  // it cannot unwind (so no suppression matches them): leak checking is off for the ranks, the
  // other ASan/UBSan checks stay on. The mpirun flags are the ones docs/training.md gives for a
  // fresh machine: run as root, and two ranks even where Open MPI counts fewer cores.
  auto two_ranks = [&](int steps, const std::string& out, bool resume) {
    const std::string log = s.dir + "/" + out + ".log";
    const std::string mpi = "ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 "
                            "mpirun --allow-run-as-root --oversubscribe -np 2 " +
                            std::string(TT_CLI_BINARY) + common(steps, out, resume) + " > " + log + " 2>&1";
    ASSERT_EQ(std::system(mpi.c_str()), 0) << read_bytes(log);
  };
  const TrainConfig cfg = read_train_config(config);
  // Per tensor: how far the two runs' updates (value - value before the step) differ, relative
  // to the update's size. Threads 1 vs 2 in one process differ by about as much (summation order).
  // (A bias right before a BatchNorm has a zero gradient in exact arithmetic: its update is
  // rounding noise, so updates are measured against at least 1% of the largest update.)
  auto compare = [&](Model& before, const std::string& one_dir, const std::string& two_dir, int64_t step) {
    SCOPED_TRACE("step " + std::to_string(step));
    auto one = make_model(cfg.model), two = make_model(cfg.model);
    const CheckpointMeta m1 = load_checkpoint(s.dir + "/" + one_dir + "/last.ckpt", *one);
    const CheckpointMeta m2 = load_checkpoint(s.dir + "/" + two_dir + "/last.ckpt", *two);
    EXPECT_EQ(m1.global_step, step);
    EXPECT_EQ(m2.global_step, step);
    EXPECT_EQ(m1.rng_state, m2.rng_state);
    auto p0 = before.params(), p1 = one->params(), p2 = two->params();
    ASSERT_EQ(p1.size(), p2.size());
    std::vector<double> diffs(p1.size()), updates(p1.size());
    double largest_update = 0;
    for (size_t k = 0; k < p1.size(); ++k) {
      for (int64_t i = 0; i < p1[k].value->size(); ++i) {
        diffs[k] = std::max(diffs[k], double(std::abs((*p1[k].value)[i] - (*p2[k].value)[i])));
        updates[k] = std::max(updates[k], double(std::abs((*p1[k].value)[i] - (*p0[k].value)[i])));
      }
      largest_update = std::max(largest_update, updates[k]);
    }
    double worst = 0;
    std::string worst_name;
    for (size_t k = 0; k < p1.size(); ++k) {
      const double r = diffs[k] / std::max(updates[k], 1e-2 * largest_update);
      if (r > worst) worst = r, worst_name = p1[k].name;
    }
    EXPECT_GT(largest_update, 1e-4) << "the weights barely moved: the comparison proves nothing";
    EXPECT_LT(worst, 1e-3) << "worst tensor " << worst_name;
    // BatchNorm running statistics (synchronised over the ranks) agree as well.
    auto b1 = one->buffers(), b2 = two->buffers();
    for (size_t k = 0; k < b1.size(); ++k)
      for (int64_t i = 0; i < b1[k].value->size(); ++i)
        ASSERT_NEAR((*b1[k].value)[i], (*b2[k].value)[i], 1e-5 * (1 + std::abs((*b1[k].value)[i]))) << b1[k].name;
    // The logged losses (averaged over the ranks) agree too: the step's row, to 6 digits.
    auto last_row = [&](const std::string& dir) {
      const std::string text = read_bytes(s.dir + "/" + dir + "/steps.csv");
      const size_t end = text.find_last_not_of('\n'), begin = text.rfind('\n', end);
      return text.substr(begin + 1, end - begin);
    };
    const std::string r1 = last_row(one_dir), r2 = last_row(two_dir);
    ASSERT_EQ(r1.substr(0, r1.find(',')), std::to_string(step)) << r1;
    std::vector<double> v1, v2;
    for (auto [row, v] : {std::pair{&r1, &v1}, std::pair{&r2, &v2}}) {
      std::stringstream ss(*row);
      for (std::string cell; std::getline(ss, cell, ',');) v->push_back(std::stod(cell));
    }
    ASSERT_EQ(v1.size(), v2.size());
    for (size_t c = 0; c < v1.size(); ++c) EXPECT_NEAR(v1[c], v2[c], 1e-6 * (1 + std::abs(v1[c]))) << "column " << c;
  };
  // Step 1 from the initialisation.
  one_process(1, "one", false);
  two_ranks(1, "two", false);
  auto init = make_model(cfg.model);
  Rng rng(cfg.loop.seed);
  init->init(&rng);
  compare(*init, "one", "two", 1);
  // Step 2 from the single process's step-1 checkpoint, for both.
  fs::copy(s.dir + "/one", s.dir + "/two_resumed", fs::copy_options::recursive);
  auto after1 = make_model(cfg.model);
  load_checkpoint(s.dir + "/one/last.ckpt", *after1);
  one_process(2, "one", true);
  two_ranks(2, "two_resumed", true);
  compare(*after1, "one", "two_resumed", 2);
}

}  // namespace
}  // namespace transteleop

namespace transteleop {
namespace {

// Every model kind runs through the loop (train, validate, checkpoint, resume exactly), with
// tiny structures so that the test stays quick.
class TrainerKindsTest : public ::testing::TestWithParam<const char*> {};

std::string tiny_model_section(const std::string& kind) {
  const std::string generator =
      "  base_channels: 4\n  residual_blocks: 1\n  pose_width: 32\n  zr_width: 32\n  joint_hidden: [32, 16]\n";
  if (kind == "teachnet")
    return "model:\n  kind: teachnet\n  stem_channels: 8\n  stage_channels: [8, 16, 16]\n  fc_widths: [32, 16]\n";
  if (kind == "ganteleop")
    return "model:\n  kind: ganteleop\n" + generator + "  discriminator: {channels: 8, layers: 2}\n";
  if (kind == "nostn") return "model:\n  kind: transteleop\n  stn: false\n" + generator;
  return "model:\n  kind: " + kind + "\n" + generator;
}

TEST_P(TrainerKindsTest, TrainsValidatesAndResumesExactly) {
  const std::string kind = GetParam();
  RunSetup s = make_setup("trainer_kind_" + kind, 2);
  s.config = write_file(s.dir + "/" + kind + ".yaml",
                        tiny_model_section(kind) + "train: {epochs: 2, batch_size: 4, seed: 3, threads: 1}\n");
  const TrainRunResult straight = train(s, "straight", false);
  EXPECT_TRUE(straight.finished);
  EXPECT_EQ(straight.global_step, 8);
  EXPECT_TRUE(std::isfinite(straight.last_val_error_rad));
  train(s, "resumed", false, 3);
  train(s, "resumed", true);
  EXPECT_EQ(read_bytes(s.dir + "/straight/last.ckpt"), read_bytes(s.dir + "/resumed/last.ckpt"));
  EXPECT_EQ(read_checkpoint_meta(s.dir + "/straight/last.ckpt").model_kind, kind == "nostn" ? "transteleop" : kind);
}

INSTANTIATE_TEST_SUITE_P(AllKinds, TrainerKindsTest,
                         ::testing::Values("transteleop", "nostn", "robotonly", "teachnet", "ganteleop"));

}  // namespace
}  // namespace transteleop

#include "train/data/pair_dataset.h"
#include "train/loop/predict.h"

namespace transteleop {
namespace {

// predict_split rebuilds the model from the checkpoint's stored config and runs it on a split:
// on the validation split, best.ckpt's predictions score exactly the best validation error the
// loop logged; the gallery images and the per-frame image error agree with each other.
TEST(PredictSplitTest, BestCheckpointReproducesTheLoggedValidationError) {
  const RunSetup s = make_setup("predict_best", 3);
  const TrainRunResult r = train(s, "run", false);
  PredictOptions o;
  o.checkpoint = s.dir + "/run/best.ckpt";
  o.data_dir = s.data;
  o.split = "val";
  o.threads = 1;
  o.gallery_frames = {5, 1};
  int64_t last_done = 0;
  o.progress = [&](int64_t done, int64_t all) {
    EXPECT_GT(done, last_done);
    EXPECT_EQ(all, 8);
    last_done = done;
  };
  const SplitPredictions p = predict_split(o);
  EXPECT_EQ(last_done, 8);
  EXPECT_EQ(p.model_kind, "transteleop");
  EXPECT_EQ(p.frames, 8);
  ASSERT_EQ(p.predicted.size(), 8u * 22);
  ASSERT_EQ(p.truth.size(), 8u * 22);
  EXPECT_EQ(p.joint_names.front(), "rh_FFJ4");
  double sum = 0;
  for (size_t i = 0; i < p.predicted.size(); ++i) sum += std::abs(double(p.predicted[i]) - p.truth[i]);
  EXPECT_NEAR(sum / double(p.predicted.size()), r.best_val_error_rad, 1e-9);

  // The truth is the dataset's, in split order.
  PairDatasetOptions dopt;
  dopt.split = "val";
  PairDataset data(s.data, dopt);
  Pair scratch;
  for (int64_t f = 0; f < 8; ++f) {
    const SampleView v = data.sample(f, &scratch);
    for (int j = 0; j < 22; ++j) ASSERT_EQ(p.truth[size_t(f * 22 + j)], v.joints_rad[j]) << f;
  }

  ASSERT_EQ(p.image_error_mm.size(), 8u);
  ASSERT_EQ(p.gallery.size(), 2u);
  EXPECT_EQ(p.gallery[0].frame, 1);
  EXPECT_EQ(p.gallery[1].frame, 5);
  for (const GalleryFrame& g : p.gallery) {
    ASSERT_EQ(g.human.size(), 96u * 96);
    ASSERT_EQ(g.warped_human.size(), 96u * 96);  // the tiny config has the STN
    ASSERT_EQ(g.generated_robot.size(), 96u * 96);
    const SampleView v = data.sample(g.frame, &scratch);
    ASSERT_TRUE(std::equal(g.true_robot.begin(), g.true_robot.end(), v.robot));
    ASSERT_TRUE(std::equal(g.human.begin(), g.human.end(), v.human));
    double e = 0;
    int64_t n = 0;
    for (size_t i = 0; i < g.true_robot.size(); ++i)
      if (g.true_robot[i] < 1) {
        e += std::abs(double(g.generated_robot[i]) - g.true_robot[i]);
        ++n;
      }
    ASSERT_GT(n, 0);
    EXPECT_NEAR(p.image_error_mm[size_t(g.frame)], 125.0 * e / double(n), 1e-9);
  }

  EXPECT_EQ(p.data_fingerprint, split_fingerprint(s.data, "val"));
  EXPECT_NE(p.data_fingerprint, split_fingerprint(s.data, "train"));
  // The size (12 = 0xc) and the trailer read as a little-endian CRC-32 (read, not checked).
  EXPECT_EQ(checkpoint_digest(write_file(s.dir + "/check.bin", std::string("abcdefgh\x26\x39\xf4\xcb", 12))),
            "c-cbf43926");
  EXPECT_THROW(checkpoint_digest(s.dir + "/missing"), Error);
  EXPECT_THROW(checkpoint_digest(write_file(s.dir + "/short.bin", "ab")), Error);

  o.gallery_frames = {8};
  EXPECT_NE(error_of([&] { predict_split(o); }).find("gallery frame 8 is outside the val split"),
            std::string::npos);
  o.gallery_frames = {};
  o.split = "test";  // the tiny dataset has none
  EXPECT_THROW(predict_split(o), Error);
}

}  // namespace
}  // namespace transteleop
