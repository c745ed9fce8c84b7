// Evaluation of a checkpoint on a split of a dataset: `transteleop evaluate`. The model is
// rebuilt from the config stored in the checkpoint, run in eval mode (BatchNorm running
// statistics, no dropout) on every sample of the split, and scored on the joint angles:
// the mean absolute error (rad, over frames and joints), the per-joint mean absolute error, and
// the fraction of frames whose maximum absolute joint error is below 0.1 / 0.2 / 0.3 rad
// (docs/paper_facts.md §5 (a), (c)). The paper's full metric set and plots are eval/'s.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace transteleop {

struct EvaluateOptions {
  std::string checkpoint;
  std::string data_dir;
  std::string split = "test";
  int threads = 0;  // 0 = every core
  int batch_size = 32;
};

struct EvaluateResult {
  std::string model_kind;
  int64_t global_step = 0;  // of the checkpoint
  int64_t frames = 0;
  double mean_abs_error_rad = 0;
  double frac_max_below_0_1 = 0, frac_max_below_0_2 = 0, frac_max_below_0_3 = 0;
  std::vector<std::string> joint_names;     // (22) docs/paper_facts.md §3 order
  std::vector<double> joint_mean_abs_error_rad;  // (22)
};

// Throws Error naming the checkpoint or the data directory for bad input.
EvaluateResult evaluate_checkpoint(const EvaluateOptions& options);

// A human-readable report (several lines).
std::string format_evaluation(const EvaluateResult& r);

}  // namespace transteleop
