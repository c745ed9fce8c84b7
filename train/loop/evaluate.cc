#include "train/loop/evaluate.h"

#include <cmath>
#include <cstdio>
#include <thread>

#include "core/error.h"
#include "core/thread_pool.h"
#include "render/shadow_builtin.h"
#include "train/data/batch_loader.h"
#include "train/data/pair_dataset.h"
#include "train/loop/checkpoint.h"
#include "train/loop/train_config.h"
#include "train/loop/val_metrics.h"

namespace transteleop {

EvaluateResult evaluate_checkpoint(const EvaluateOptions& o) {
  const CheckpointMeta saved = read_checkpoint_meta(o.checkpoint);
  const TrainConfig cfg = parse_train_config(saved.config_text, o.checkpoint + " (its stored config)");
  std::unique_ptr<Model> model = make_model(cfg.model);
  const CheckpointMeta meta = load_checkpoint(o.checkpoint, *model);
  PairDatasetOptions dopt;
  dopt.split = o.split;
  PairDataset data(o.data_dir, dopt);
  const int threads = o.threads > 0 ? o.threads : std::max(1, int(std::thread::hardware_concurrency()));
  ThreadPool pool(threads);
  ExecContext ctx(&pool);
  ctx.training = false;
  ctx.bf16 = cfg.loop.bf16;
  ctx.winograd = cfg.loop.winograd;
  BatchLoaderOptions lopt;
  lopt.batch_size = std::min<int64_t>(o.batch_size, std::max<int64_t>(2, data.size()));
  lopt.shuffle = false;
  lopt.augment = false;
  lopt.drop_last = false;
  BatchLoader loader(data, lopt);
  ValMetrics metrics;
  const std::vector<std::string> names = shadow_release_joint_names();
  std::vector<double> joint_sum(names.size(), 0.0);
  Batch batch;
  for (int64_t s = 0; s < loader.steps_per_epoch(); ++s) {
    loader.next(&batch);
    if (batch.size() == 0) continue;
    const Tensor& pred = model->predict_joints(ctx, batch);
    metrics.add(pred, batch.joints);
    const int J = pred.dim(1);
    TT_CHECK(J == int(names.size()), "model predicts ", J, " joints");
    for (int64_t i = 0; i < pred.size(); ++i)
      joint_sum[size_t(i % J)] += std::abs(double(pred[i]) - batch.joints[i]);
  }
  EvaluateResult r;
  r.model_kind = meta.model_kind;
  r.global_step = meta.global_step;
  r.frames = metrics.frames();
  r.mean_abs_error_rad = metrics.mean_abs_error_rad();
  r.frac_max_below_0_1 = metrics.fraction_max_below(0.1);
  r.frac_max_below_0_2 = metrics.fraction_max_below(0.2);
  r.frac_max_below_0_3 = metrics.fraction_max_below(0.3);
  r.joint_names = names;
  for (double s : joint_sum) r.joint_mean_abs_error_rad.push_back(r.frames ? s / double(r.frames) : NAN);
  return r;
}

std::string format_evaluation(const EvaluateResult& r) {
  char buf[256];
  std::string s;
  std::snprintf(buf, sizeof buf,
                "%s checkpoint at step %lld on %lld frames:\n  mean absolute joint error %.4f rad\n"
                "  frames with max joint error < 0.1 / 0.2 / 0.3 rad: %.1f%% / %.1f%% / %.1f%%\n"
                "  per joint (mean absolute error, rad):\n",
                r.model_kind.c_str(), (long long)r.global_step, (long long)r.frames, r.mean_abs_error_rad,
                100 * r.frac_max_below_0_1, 100 * r.frac_max_below_0_2, 100 * r.frac_max_below_0_3);
  s += buf;
  for (size_t j = 0; j < r.joint_names.size(); ++j) {
    std::snprintf(buf, sizeof buf, "    %-6s %.4f%s", r.joint_names[j].c_str(), r.joint_mean_abs_error_rad[j],
                  (j % 4 == 3 || j + 1 == r.joint_names.size()) ? "\n" : "   ");
    s += buf;
  }
  return s;
}

}  // namespace transteleop
