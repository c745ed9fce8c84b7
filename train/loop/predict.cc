#include "train/loop/predict.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include "core/crc32.h"
#include "core/error.h"
#include "core/thread_pool.h"
#include "render/shadow_builtin.h"
#include "train/data/batch_loader.h"
#include "train/data/pair_dataset.h"
#include "train/loop/checkpoint.h"
#include "train/loop/train_config.h"
#include "train/model/model.h"

namespace transteleop {

namespace {

std::string hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08x", v);
  return buf;
}

// Half the robot crop's depth cube in mm: the generator config's robot_crop.cube_size_mm / 2
// (KeypointCropOptions' default 250 mm when the key is absent or the text is not YAML).
double robot_half_range_mm(const std::string& generator_config) {
  double cube = 250.0;
  try {
    const YAML::Node root = YAML::Load(generator_config);
    if (root["robot_crop"] && root["robot_crop"]["cube_size_mm"])
      cube = root["robot_crop"]["cube_size_mm"].as<double>();
  } catch (const YAML::Exception&) {
  }
  return cube / 2;
}

std::vector<float> image_of(const Tensor& t, int64_t n) {
  const int64_t px = t.size() / t.dim(0);
  return std::vector<float>(t.data() + n * px, t.data() + (n + 1) * px);
}

}  // namespace

std::string split_fingerprint(const std::string& data_dir, const std::string& split) {
  PairDatasetOptions dopt;
  dopt.split = split;
  dopt.storage = PairDatasetOptions::Storage::kStream;
  PairDataset data(data_dir, dopt);
  const std::string& f = data.fingerprint();
  return hex32(crc32_update(0, reinterpret_cast<const uint8_t*>(f.data()), f.size()));
}

std::string checkpoint_digest(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(str("checkpoint '", path, "': cannot open"));
  const std::streamoff size = in.tellg();
  if (size < 4) throw Error(str("checkpoint '", path, "': ", size, " bytes, too short to be one"));
  uint8_t b[4];
  in.seekg(size - 4);
  in.read(reinterpret_cast<char*>(b), 4);
  if (!in) throw Error(str("checkpoint '", path, "': cannot read its last 4 bytes"));
  const uint32_t stored = uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
  char buf[40];
  std::snprintf(buf, sizeof buf, "%llx-%08x", static_cast<unsigned long long>(size), stored);
  return buf;
}

SplitPredictions predict_split(const PredictOptions& o) {
  const CheckpointMeta saved = read_checkpoint_meta(o.checkpoint);
  const TrainConfig cfg =
      parse_train_config(saved.config_text, o.checkpoint + " (its stored config)");
  std::unique_ptr<Model> model = make_model(cfg.model);
  const CheckpointMeta meta = load_checkpoint(o.checkpoint, *model);
  PairDatasetOptions dopt;
  dopt.split = o.split;
  PairDataset data(o.data_dir, dopt);
  for (int64_t f : o.gallery_frames)
    if (f < 0 || f >= data.size())
      throw Error(str("gallery frame ", f, " is outside the ", o.split, " split of '", o.data_dir,
                      "' (", data.size(), " frames)"));
  const int threads =
      o.threads > 0 ? o.threads : std::max(1, int(std::thread::hardware_concurrency()));
  ThreadPool pool(threads);
  ExecContext ctx(&pool);
  ctx.training = false;
  ctx.bf16 = cfg.loop.bf16;
  ctx.winograd = cfg.loop.winograd;
  BatchLoaderOptions lopt;
  lopt.batch_size = int(std::min<int64_t>(o.batch_size, std::max<int64_t>(2, data.size())));
  lopt.shuffle = false;
  lopt.augment = false;
  lopt.drop_last = false;
  BatchLoader loader(data, lopt);

  SplitPredictions r;
  r.checkpoint = o.checkpoint;
  r.model_kind = meta.model_kind;
  r.global_step = meta.global_step;
  r.data_dir = o.data_dir;
  r.split = o.split;
  const std::string& f = data.fingerprint();
  r.data_fingerprint = hex32(crc32_update(0, reinterpret_cast<const uint8_t*>(f.data()), f.size()));
  r.joint_names = shadow_release_joint_names();
  r.joints = int(r.joint_names.size());
  const double half_range_mm = robot_half_range_mm(data.generator_config());
  r.predicted.reserve(size_t(data.size() * r.joints));
  r.truth.reserve(size_t(data.size() * r.joints));
  Batch batch;
  for (int64_t s = 0; s < loader.steps_per_epoch(); ++s) {
    loader.next(&batch);
    if (batch.size() == 0) continue;
    const Tensor& pred = model->predict_joints(ctx, batch);
    TT_CHECK(pred.dim(1) == r.joints, "model predicts ", pred.dim(1), " joints, expected ",
             r.joints);
    r.predicted.insert(r.predicted.end(), pred.data(), pred.data() + pred.size());
    r.truth.insert(r.truth.end(), batch.joints.data(), batch.joints.data() + batch.joints.size());
    const Model::PredictedImages images = model->last_images();
    const int64_t px = batch.robot.size() / batch.size();
    for (int64_t n = 0; n < batch.size(); ++n) {
      const int64_t frame = batch.sample_index[size_t(n)];
      if (images.generated) {
        const float* g = images.generated->data() + n * px;
        const float* t = batch.robot.data() + n * px;
        double sum = 0;
        int64_t count = 0;
        for (int64_t i = 0; i < px; ++i)
          if (t[i] < 1.0f) {
            sum += std::abs(double(g[i]) - double(t[i]));
            ++count;
          }
        r.image_error_mm.push_back(count ? half_range_mm * sum / double(count) : 0.0);
      }
      if (std::find(o.gallery_frames.begin(), o.gallery_frames.end(), frame) ==
          o.gallery_frames.end())
        continue;
      GalleryFrame g;
      g.frame = frame;
      g.human = image_of(batch.human, n);
      g.true_robot = image_of(batch.robot, n);
      if (images.warped_input) g.warped_human = image_of(*images.warped_input, n);
      if (images.generated) g.generated_robot = image_of(*images.generated, n);
      r.gallery.push_back(std::move(g));
    }
    r.frames += batch.size();
    if (o.progress) o.progress(r.frames, data.size());
  }
  TT_CHECK(r.frames == data.size(), "predicted ", r.frames, " frames of ", data.size());
  std::sort(r.gallery.begin(), r.gallery.end(),
            [](const GalleryFrame& a, const GalleryFrame& b) { return a.frame < b.frame; });
  return r;
}

}  // namespace transteleop
