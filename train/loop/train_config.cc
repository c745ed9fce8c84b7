#include "train/loop/train_config.h"

#include <fstream>
#include <sstream>

#include "core/config_reader.h"

namespace transteleop {

namespace {

TrainConfig read(ConfigReader root, const std::string& text, const std::string& origin) {
  TrainConfig c;
  c.path = origin;
  c.text = text;
  c.model = read_model_config(root);

  ConfigReader t = root.section("train");
  LoopConfig& l = c.loop;
  l.epochs = t.get("epochs", l.epochs);
  l.batch_size = t.get("batch_size", l.batch_size);
  l.seed = t.get<uint64_t>("seed", l.seed);
  l.threads = t.get("threads", l.threads);
  l.bf16 = t.get("bf16", l.bf16);
  l.winograd = t.get("winograd", l.winograd);
  l.max_steps = t.get<int64_t>("max_steps", l.max_steps);
  l.max_minutes = t.get("max_minutes", l.max_minutes);
  l.checkpoint_every_steps = t.get<int64_t>("checkpoint_every_steps", l.checkpoint_every_steps);
  l.log_every_steps = t.get<int64_t>("log_every_steps", l.log_every_steps);
  t.finish();
  auto bad = [&](const std::string& section, const std::string& key, const std::string& expected,
                 const std::string& found) {
    return Error(str(origin, " (section ", section, "): key '", key, "' expects ", expected,
                     ", found ", found));
  };
  if (l.epochs < 1) throw bad("train", "epochs", "an integer >= 1", std::to_string(l.epochs));
  if (l.batch_size < 2)
    throw bad("train", "batch_size", "an integer >= 2 (BatchNorm needs two samples)",
              std::to_string(l.batch_size));
  if (l.threads < 0) throw bad("train", "threads", "0 (all cores) or more", std::to_string(l.threads));
  if (l.max_steps < 0) throw bad("train", "max_steps", "0 (no limit) or more", std::to_string(l.max_steps));
  if (l.max_minutes < 0) throw bad("train", "max_minutes", "0 (no limit) or more", std::to_string(l.max_minutes));
  if (l.checkpoint_every_steps < 0)
    throw bad("train", "checkpoint_every_steps", "0 (epoch ends only) or more",
              std::to_string(l.checkpoint_every_steps));
  if (l.log_every_steps < 1) throw bad("train", "log_every_steps", "an integer >= 1", std::to_string(l.log_every_steps));

  ConfigReader d = root.section("data");
  DataConfig& dc = c.data;
  dc.train_split = d.get("train_split", dc.train_split);
  dc.val_split = d.get("val_split", dc.val_split);
  dc.ram_budget_gb = d.get("ram_budget_gb", dc.ram_budget_gb);
  dc.prefetch = d.get("prefetch", dc.prefetch);
  dc.shuffle_window_blocks = d.get("shuffle_window_blocks", dc.shuffle_window_blocks);
  dc.max_val_samples = d.get<int64_t>("max_val_samples", dc.max_val_samples);
  ConfigReader a = d.section("augment");
  dc.augment.depth_jitter = a.get("depth_jitter", dc.augment.depth_jitter);
  dc.augment.rotation = a.get("rotation", dc.augment.rotation);
  dc.augment.rotation_range_deg = a.get("rotation_range_deg", dc.augment.rotation_range_deg);
  a.finish();
  d.finish();
  for (const std::string* s : {&dc.train_split, &dc.val_split})
    if (*s != "train" && *s != "val" && *s != "test")
      throw bad("data", s == &dc.train_split ? "train_split" : "val_split", "train, val or test",
                "'" + *s + "'");
  if (dc.ram_budget_gb < 0) throw bad("data", "ram_budget_gb", "a number >= 0", std::to_string(dc.ram_budget_gb));
  if (dc.prefetch < 1) throw bad("data", "prefetch", "an integer >= 1", std::to_string(dc.prefetch));
  if (dc.shuffle_window_blocks < 0)
    throw bad("data", "shuffle_window_blocks", "0 (full shuffle) or more", std::to_string(dc.shuffle_window_blocks));
  if (dc.augment.rotation_range_deg < 0 || dc.augment.rotation_range_deg > 180)
    throw bad("data.augment", "rotation_range_deg", "a number in [0, 180]",
              std::to_string(dc.augment.rotation_range_deg));
  root.finish();
  return c;
}

}  // namespace

TrainConfig read_train_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(str("training config '", path, "': cannot open (does the file exist?)"));
  std::stringstream ss;
  ss << in.rdbuf();
  return read(ConfigReader::load(path), ss.str(), path);
}

TrainConfig parse_train_config(const std::string& text, const std::string& origin) {
  return read(ConfigReader::parse(text, origin), text, origin);
}

}  // namespace transteleop
