// The loop's validation (rank 0, at each epoch end): the model in eval mode over the validation
// split in order, the whole split or its first max_val_samples, in batches of up to batch_size.
#pragma once

#include <cstdint>

#include "nn/exec_context.h"
#include "train/data/batch_loader.h"
#include "train/data/pair_dataset.h"
#include "train/loop/train_config.h"
#include "train/loop/val_metrics.h"
#include "train/model/model.h"

namespace transteleop {

class Validation {
 public:
  // `val_set` must outlive this object.
  Validation(const PairDataset& val_set, const TrainConfig& cfg);

  // Sets ctx->training to false for the pass and back to true after it.
  ValMetrics run(Model& model, ExecContext* ctx);

 private:
  static BatchLoaderOptions loader_options(const PairDataset& val_set, const TrainConfig& cfg);

  BatchLoader loader_;
  int64_t steps_ = 0;
};

}  // namespace transteleop
