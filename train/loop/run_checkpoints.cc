#include "train/loop/run_checkpoints.h"

#include <sstream>

#include "core/error.h"

namespace transteleop {

namespace fs = std::filesystem;

namespace {

std::string rng_state(const Rng& rng) {
  std::ostringstream os;
  os << rng.engine();
  return os.str();
}

void set_rng_state(Rng* rng, const std::string& state, const std::string& path) {
  std::istringstream is(state);
  is >> rng->engine();
  if (is.fail()) throw Error(str("checkpoint '", path, "': unreadable random generator state"));
}

}  // namespace

RunCheckpoints::RunCheckpoints(const std::string& run_dir, bool resume)
    : last_(fs::path(run_dir) / "last.ckpt"), best_(fs::path(run_dir) / "best.ckpt") {
  if (!resume && fs::exists(last_))
    throw Error(str("run directory '", run_dir, "' already holds a run (", last_.string(),
                    "); pass --resume to continue it, or choose another --out"));
  if (resume && !fs::exists(last_))
    throw Error(str("--resume: run directory '", run_dir, "' has no checkpoint (", last_.string(),
                    " is missing)"));
}

CheckpointMeta RunCheckpoints::resume(Model* model, Rng* rng, const std::string& data_fingerprint,
                                      const std::string& data_dir) const {
  const CheckpointMeta saved = read_checkpoint_meta(last_.string());
  if (saved.data_fingerprint != data_fingerprint)
    throw Error(str("--resume: checkpoint '", last_.string(),
                    "' was trained on other data (fingerprint ", saved.data_fingerprint, "; '",
                    data_dir, "' has ", data_fingerprint, ")"));
  CheckpointMeta meta = load_checkpoint(last_.string(), *model);
  set_rng_state(rng, meta.rng_state, last_.string());
  return meta;
}

void RunCheckpoints::save_last(CheckpointMeta* meta, Model& model, const Rng& rng,
                               BatchPosition position) const {
  meta->rng_state = rng_state(rng);
  meta->epoch = position.epoch;
  meta->step_in_epoch = position.step;
  write_checkpoint(last_.string(), *meta, model);
}

void RunCheckpoints::save_epoch_end(CheckpointMeta* meta, Model& model, const Rng& rng,
                                    BatchPosition position, int64_t epoch,
                                    double val_error_rad) const {
  const bool best = val_error_rad < meta->best_val_error_rad;
  if (best) {
    meta->best_val_error_rad = val_error_rad;
    meta->best_epoch = epoch;
  }
  save_last(meta, model, rng, position);
  if (best) {
    const fs::path tmp = best_.string() + ".partial";
    fs::copy_file(last_, tmp, fs::copy_options::overwrite_existing);
    fs::rename(tmp, best_);
  }
}

}  // namespace transteleop
