#include "train/loop/validation.h"

#include <algorithm>

namespace transteleop {

BatchLoaderOptions Validation::loader_options(const PairDataset& val_set, const TrainConfig& cfg) {
  BatchLoaderOptions o;
  o.batch_size = std::min<int64_t>(cfg.loop.batch_size, std::max<int64_t>(2, val_set.size()));
  o.shuffle = false;
  o.augment = false;
  o.drop_last = false;
  o.prefetch = 1;
  return o;
}

Validation::Validation(const PairDataset& val_set, const TrainConfig& cfg)
    : loader_(val_set, loader_options(val_set, cfg)), steps_(loader_.steps_per_epoch()) {
  const int64_t batch = loader_options(val_set, cfg).batch_size;
  if (cfg.data.max_val_samples > 0)
    steps_ = std::min(steps_, (cfg.data.max_val_samples + batch - 1) / batch);
}

ValMetrics Validation::run(Model& model, ExecContext* ctx) {
  ValMetrics m;
  ctx->training = false;
  Batch batch;
  loader_.seek({0, 0});
  for (int64_t s = 0; s < steps_; ++s) {
    loader_.next(&batch);
    if (batch.size() == 0) continue;
    m.add(model.predict_joints(*ctx, batch), batch.joints);
  }
  ctx->training = true;
  return m;
}

}  // namespace transteleop
