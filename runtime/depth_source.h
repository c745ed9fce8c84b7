// Where the hand pipeline's depth frames come from. A source is polled: latest(now) gives the
// newest frame captured at or before `now` (the pipeline's clock, clock.h), which may be the one
// it gave last time (same frame_id) when no newer one exists; the pipeline decides what an old
// frame means (stale, hand_pipeline.h).
//
//   PngDirectorySource   16-bit PNG depth frames (mm) of a directory, in name order, played at
//                        a set rate from the first poll on, optionally looped;
//   SyntheticHandSource  the forearm camera's view of the rendered human hand (and forearm)
//                        doing a scripted open/close motion (hand_motion.h), as the dataset
//                        renders it, at a set rate;
//   PushedFrameSource    frames handed in by another thread (a ROS topic's callback) or a
//                        test: a one-frame mailbox.
// A real depth camera comes in through its ROS driver's topic (no camera driver is packaged in
// Debian 12): a PushedFrameSource fed by the subscriber.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/depth_renderer.h"
#include "render/forearm.h"
#include "render/human_hand_model.h"
#include "render/human_hand_skinning.h"
#include "render/sensor_noise.h"
#include "runtime/hand_motion.h"

namespace transteleop {

struct DepthFrame {
  // (H, W) depth along the optical axis in mm, 0 = no reading: CV_16UC1 as cameras and ROS
  // 16UC1 give it (CV_32FC1 mm is accepted too; NaN is not a valid reading in either).
  cv::Mat depth_mm{};
  double capture_time_s = 0.0;  // on the pipeline's clock
  int64_t frame_id = -1;        // increases with every new frame of a source
};

class DepthSource {
 public:
  virtual ~DepthSource() = default;
  // The newest frame captured at or before now_s into *frame; false when there is none (yet).
  // Errors reading a frame throw Error naming it; the next poll goes on with later frames.
  virtual bool latest(double now_s, DepthFrame* frame) = 0;
  // True once a finite source has shown its last frame for a whole frame period.
  virtual bool finished() const { return false; }
  // The frame size the source delivers (a frame of another size is a broken frame).
  virtual cv::Size frame_size() const = 0;
  virtual std::string description() const = 0;
};

// Frame k of the play is shown from start + k / rate_hz on, start = the time of the first poll.
struct PlaybackClock {
  double rate_hz = 30.0;
  double start_s = 0.0;
  bool started = false;
  // The index of the frame showing at now_s (starting the play on the first call).
  int64_t index_at(double now_s);
  double capture_time_s(int64_t index) const { return start_s + double(index) / rate_hz; }
};

struct PngDirectoryOptions {
  std::string directory{};
  double rate_hz = 30.0;  // the SR300's depth rate
  bool loop = false;      // after the last file, start again at the first (frame ids go on)
};

class PngDirectorySource : public DepthSource {
 public:
  // Lists the directory's *.png files (sorted by name) and reads the first one for the frame
  // size. Throws Error naming the directory when it is missing or holds no PNG, the rate is not
  // positive, or the first file is not a 16-bit single-channel PNG.
  explicit PngDirectorySource(const PngDirectoryOptions& options);

  bool latest(double now_s, DepthFrame* frame) override;
  bool finished() const override { return finished_; }
  cv::Size frame_size() const override { return size_; }
  std::string description() const override;

  const std::vector<std::string>& files() const { return files_; }

 private:
  PngDirectoryOptions options_;
  std::vector<std::string> files_;
  cv::Size size_;
  PlaybackClock play_;
  DepthFrame current_;      // the last frame read (frame_id -1: none)
  int64_t failed_id_ = -1;  // a frame whose file could not be read (not retried)
  bool finished_ = false;
};

struct SyntheticSourceOptions {
  double rate_hz = 30.0;
  HandMotionOptions motion{};
  HandSide side = HandSide::kRight;
  std::string mesh_path{};  // "" = default_human_hand_path(side)
  ForearmCameraMount mount{};
  bool forearm = true;  // render the operator's forearm too, as the real camera sees it
  ForearmShape forearm_shape{};
  // SR300-like noise (render/sensor_noise.h), seeded by (motion.seed, frame id): the same frame
  // always gets the same noise.
  bool sensor_noise = true;
  SensorNoiseOptions noise{};
};

// Throws Error naming the field for a non-positive rate and for invalid motion, mount, forearm
// or noise options.
void validate_synthetic_source(const SyntheticSourceOptions& options);

class SyntheticHandSource : public DepthSource {
 public:
  // Loads the hand mesh (Error naming the file when it is missing: scripts/setup.sh fetches it)
  // and makes an OSMesa renderer of its own (the source belongs to one thread).
  explicit SyntheticHandSource(const SyntheticSourceOptions& options);
  ~SyntheticHandSource() override;

  // Renders frame k (the hand posed at the motion's time k / rate) when it is newer than the last
  // one given; frame_id k, capture time start + k / rate.
  bool latest(double now_s, DepthFrame* frame) override;
  cv::Size frame_size() const override;
  std::string description() const override;

  // The frame at motion time t_s (seconds from the start of the motion), rendered now: the full
  // 640x480 sensor frame, CV_16UC1 mm; noise_seed selects the sensor noise when it is on.
  cv::Mat render_at(double t_s, uint64_t noise_seed);
  const Camera& camera() const { return camera_; }
  const ScriptedHandMotion& motion() const { return motion_; }

 private:
  SyntheticSourceOptions options_;
  ScriptedHandMotion motion_;
  std::unique_ptr<HumanHandModel> model_;
  std::unique_ptr<DepthRenderer> renderer_;
  Camera camera_;
  PosedHand posed_;
  TriangleMesh forearm_mesh_;
  cv::Mat1f window_mm_;  // the rendered window of the frame
  PlaybackClock play_;
  DepthFrame current_;
};

// A one-frame mailbox: push() (any thread) replaces the frame, latest() gives the newest pushed
// one. The pusher stamps frames on the pipeline's clock (a ROS source converts its header
// stamps) and hands over a cv::Mat it no longer writes to (frames are shared, not copied).
class PushedFrameSource : public DepthSource {
 public:
  PushedFrameSource(cv::Size frame_size, std::string description);

  // Sets frame.frame_id to the next id (0, 1, ...) and stores it.
  void push(DepthFrame frame);
  void finish();  // no more frames will come

  bool latest(double now_s, DepthFrame* frame) override;
  bool finished() const override;
  cv::Size frame_size() const override { return size_; }
  std::string description() const override { return description_; }

 private:
  cv::Size size_;
  std::string description_;
  mutable std::mutex mutex_;
  DepthFrame newest_;  // guarded by mutex_
  int64_t next_id_ = 0;
  bool finished_ = false;
};

}  // namespace transteleop
