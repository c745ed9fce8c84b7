// One run scored on one split, with a cache: `transteleop evaluate --runs ...` and the ablation
// score each run through this. The cache entry is keyed by the checkpoint's digest and the
// split's fingerprint (train/loop/predict.h), so re-evaluating an unchanged run on unchanged
// data reads its per-frame errors back instead of running the model, and adding a run to a
// report evaluates only that run.
//
//   CACHE/<checkpoint size>-<checkpoint crc>-<data fingerprint>/
//     frame_errors.csv   eval/metrics.h write_frame_errors_csv (all the metrics need)
//     run.txt            model kind, global step, checkpoint path, data directory, split
//     gallery.png        the gallery figure (models with a decoder)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "eval/metrics.h"

namespace transteleop {

struct RunEvaluationOptions {
  std::string run;         // a run directory (its checkpoint_name is used) or a .ckpt file
  std::string label;       // the run's name in the report ("" = the run directory's name)
  std::string checkpoint_name = "best.ckpt";
  std::string data_dir, split = "test";
  std::string cache_dir;   // "" = no cache
  bool read_cache = true;  // false: evaluate again, and replace the cache entry
  int threads = 0;
  int gallery_frames = 4;  // frames evenly spread over the split
  MetricsOptions metrics;
  FILE* log = stderr;      // progress bar and notes; nullptr: silent
};

struct RunEvaluation {
  std::string label, checkpoint;
  FrameErrors errors;
  RunMetrics metrics;
  std::string gallery_png;  // absolute path, "" when the model has no decoder
  bool from_cache = false;
};

// The checkpoint a run argument names: the argument itself when it is a file, else
// RUN/checkpoint_name. Error naming the run when neither exists.
std::string resolve_run_checkpoint(const std::string& run, const std::string& checkpoint_name);

// Error naming the run, the checkpoint or the data (as predict_split) for bad input.
RunEvaluation evaluate_run(const RunEvaluationOptions& options);

// The gallery frames for a split of `frames`: `count` indices evenly spread, first at 0.
std::vector<int64_t> gallery_frame_indices(int64_t frames, int count);

}  // namespace transteleop
