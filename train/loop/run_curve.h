// loss_curve.png of a run directory, drawn from its RunLog: the training loss terms by step
// (smoothed on long runs) above the validation error and the training total by epoch.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "train/loop/run_log.h"

namespace transteleop {

// out[i] = the mean of the finite y[j] for |j - i| <= half (the window cut at the ends); NaN
// where the window holds no finite value.
std::vector<double> centred_moving_mean(const std::vector<double>& y, size_t half);

// Writes the curves of `log` to `path` (PNG). The step panel shows each loss term as a centred
// moving mean over 1% of the steps (per-step losses are noisy), the raw values on runs of fewer
// than 200 steps. Throws Error naming the file when it cannot be written.
void write_run_curve(const RunLog& log, const std::string& model_kind, const std::string& path);

}  // namespace transteleop
