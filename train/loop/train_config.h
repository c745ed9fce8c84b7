// The loop's sections of a training YAML (configs/train/*.yaml): `train:` (epochs, batch, seed,
// threads, precision, stopping budget, checkpoint cadence) and `data:` (splits, RAM budget,
// augmentation, prefetch). The `model:`, `loss:` and `optimizer:` sections are model_config.h's.
#pragma once

#include <cstdint>
#include <string>

#include "train/data/augment.h"
#include "train/losses/reconstruction_loss.h"
#include "train/model/model_config.h"

namespace transteleop {

struct LoopConfig {
  int epochs = 150;              // docs/paper_facts.md §2 (the release)
  int batch_size = 32;           // the global batch, over all ranks
  uint64_t seed = 1;             // init, data order, augmentation, dropout
  int threads = 0;               // per process; 0 = every core of the machine (divided by ranks)
  bool bf16 = false;             // bf16 matrix inputs (fp32 master weights)
  bool winograd = true;          // Winograd kernels for the fp32 3x3 stride-1 convs (ExecContext)
  int64_t max_steps = 0;         // stop (with a checkpoint) after this many steps in all; 0 = none
  double max_minutes = 0;        // stop (with a checkpoint) after this much wall time; 0 = none
  int64_t checkpoint_every_steps = 0;  // a checkpoint also every this many steps; 0 = epoch ends
  int64_t log_every_steps = 10;  // progress line cadence when stderr is not a terminal
};

struct DataConfig {
  std::string train_split = "train";
  std::string val_split = "val";
  double ram_budget_gb = 4;      // shards are held in RAM below this, streamed above
  int prefetch = 2;              // batches the loader thread prepares ahead
  // 0: a full shuffle each epoch. k > 0: shuffle blocks of 64 samples, then samples within runs
  // of k blocks, so a streamed epoch reads each block once (train/data/sample_order.h). Part of
  // the data order: the same value gives the same batches in RAM and streaming mode.
  int shuffle_window_blocks = 0;
  int64_t max_val_samples = 0;   // validate on the first this many val samples; 0 = all
  AugmentOptions augment;        // human image only (docs/paper_facts.md §2)
};

struct TrainConfig {
  std::string path;  // the file it was read from
  std::string text;  // its contents (stored in checkpoints)
  ModelConfig model;
  LoopConfig loop;
  DataConfig data;
};

// Reads every section of a training config; throws Error naming the file and key for an unknown
// key (with the closest valid one) or a bad value.
TrainConfig read_train_config(const std::string& path);
TrainConfig parse_train_config(const std::string& text, const std::string& origin);

}  // namespace transteleop
