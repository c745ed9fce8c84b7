// What eval/ asks of train/: a checkpoint's predictions on every frame of a dataset split, with
// the ground truth beside them, in the split's frame order. The model is rebuilt from the
// config stored in the checkpoint and run in eval mode (BatchNorm running statistics, no
// dropout). Everything eval/ scores is computed from this, so the metrics never see a model.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace transteleop {

struct PredictOptions {
  std::string checkpoint;
  std::string data_dir;
  std::string split = "test";
  int threads = 0;  // 0 = every core
  int batch_size = 32;
  // Frames (indices into the split) whose images to keep for the gallery.
  std::vector<int64_t> gallery_frames;
  // Called after each batch with (frames done, frames in all), for a progress bar.
  std::function<void(int64_t, int64_t)> progress;
};

// One gallery frame's images: 96x96 crops in [-1, 1], background +1, row-major. The warped
// input and the generated robot image are empty for a model without them (TeachNet, Robotonly
// has no STN; the no-STN variant has no warped input).
struct GalleryFrame {
  int64_t frame = 0;
  std::vector<float> human, warped_human, generated_robot, true_robot;
};

struct SplitPredictions {
  std::string checkpoint;
  std::string model_kind;  // "transteleop", "robotonly", "teachnet", "ganteleop"
  int64_t global_step = 0;
  std::string data_dir, split;
  std::string data_fingerprint;  // split_fingerprint() of the data scored
  int64_t frames = 0;
  int joints = 22;                   // docs/paper_facts.md §3 order
  std::vector<std::string> joint_names;  // (22)
  std::vector<float> predicted;      // (frames, 22) rad
  std::vector<float> truth;          // (frames, 22) rad
  // Per frame: the mean absolute depth error (mm) of the generated robot image on the true
  // robot image's foreground (pixels < 1), through the crop's depth window (half range in mm
  // times the normalised difference). Empty when the model has no decoder.
  std::vector<double> image_error_mm;
  std::vector<GalleryFrame> gallery;
};

// Throws Error naming the checkpoint or the data directory for bad input.
SplitPredictions predict_split(const PredictOptions& options);

// A short digest (hex) of which samples a split holds, in which order, with which contents
// (the shards' stored per-sample CRCs): equal digests mean the same frames. Cheap: reads the
// shards' attributes and checksums only. Error naming the directory as PairDataset does.
std::string split_fingerprint(const std::string& data_dir, const std::string& split);

// A checkpoint's identity, without reading it whole: its size and the CRC-32 of its contents
// that it stores in its last 4 bytes (train/loop/checkpoint.h), as "<size hex>-<crc hex>". (The
// CRC-32 of the whole file would not do: a message followed by its own CRC-32 always has the
// same CRC-32.) Error naming the file if it cannot be read or is shorter than 4 bytes.
std::string checkpoint_digest(const std::string& path);

}  // namespace transteleop
