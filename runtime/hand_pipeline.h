// The hand teleop pipeline: depth source -> crop -> network -> post-processing -> hand command,
// at 10 Hz (the hand's trajectory control, docs/paper_facts.md section 6), on an injectable clock.
//
// Each tick, at its slot on the rate's grid:
//   1. poll the source for its newest frame (depth_source.h);
//   2. check it: a frame that is empty, not CV_16UC1 / CV_32FC1, not the source's frame size,
//      holds a non-finite depth, is not newer than the last accepted one, or is older than
//      stale_after_s (also: no new frame for stale_after_s) is rejected;
//   3. crop the hand (render/hand_crop.h crop_hand with the model's options, buffers reused); a
//      frame without a hand is rejected;
//   4. run the predictor on the (S, S) crop; an exception or a non-finite joint rejects it;
//   5. post-process (hand_postprocess.h) and send the command.
// A rejected frame is a counted warning (printed when a run of the same problem starts) and the
// tick sends the last safe command again (held = true); before the first good frame nothing is
// sent. A tick without a newer frame that is not yet stale holds silently (a source slower than
// the loop). A tick throws nothing (a source's or the predictor's exception is a rejection) and,
// past the first frames, allocates nothing of its own on a good frame (its buffers are kept;
// a rejection's message may allocate).
//
// Timing: each tick stamps capture (the frame's capture time), received, cropped, inferred,
// post-processed and sent on the clock; the pipeline keeps each stage's durations (capture =
// the frame's age when received; total = capture to send) and reports median and p99. A tick
// that sends after its slot's end misses its deadline; run() then skips to the next slot on the
// grid (the slots passed over are counted as skipped).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "core/config_reader.h"
#include "render/hand_crop.h"
#include "runtime/clock.h"
#include "runtime/depth_source.h"
#include "runtime/hand_command.h"
#include "runtime/hand_postprocess.h"
#include "runtime/stage_stats.h"

namespace transteleop {

struct HandLoopOptions {
  double rate_hz = 10.0;
  double stale_after_s = 0.3;     // no frame for this long: stale
  size_t stats_capacity = 36000;  // durations kept per stage (an hour at 10 Hz)
};

// configs/runtime/hand.yaml: sections `loop` (rate_hz, stale_after_s) and `postprocess`
// (hand_postprocess.h).
struct HandConfig {
  HandLoopOptions loop{};
  HandPostprocessConfig postprocess{};
};
// Throws Error naming the field: rate or stale time not positive and finite.
void validate_hand_loop(const HandLoopOptions& options);
HandConfig read_hand_config(ConfigReader root);

// The network as the pipeline sees it (the runtime engine, or any function in tests).
struct HandPredictor {
  std::vector<std::string> joint_names{};        // (J), the output order
  std::vector<double> lower_rad{}, upper_rad{};  // (J), the joint limits
  int input_size_px = 96;                        // S: the input is the (S, S) crop, row-major
  // Writes J joint angles in rad for one input of S * S floats in [-1, 1].
  std::function<void(const float* input, float* joints_rad)> predict{};
};

// Why a tick held its command (kNone: it sent a new one).
enum class FrameProblem : int {
  kNone = 0,
  kNoNewFrame,  // no newer frame yet, not stale: not a warning
  kStale,
  kEmpty,
  kWrongFormat,
  kWrongSize,
  kNonFinite,
  kOutOfOrder,
  kNoHand,
  kPredictorError,
  kBadPrediction,
  kSourceError,
};
inline constexpr int kNumFrameProblems = 12;
const char* frame_problem_name(FrameProblem problem);  // "stale", "no hand", ...

struct HandPipelineCounts {
  int64_t ticks = 0;
  int64_t new_commands = 0;   // sent from a fresh frame
  int64_t held_commands = 0;  // the last safe command sent again
  int64_t no_command = 0;     // ticks before the first good frame (nothing sent)
  int64_t deadline_misses = 0;
  int64_t skipped_ticks = 0;                          // slots run() passed over after an overrun
  std::array<int64_t, kNumFrameProblems> problems{};  // ticks per FrameProblem

  int64_t count(FrameProblem p) const { return problems[static_cast<int>(p)]; }
  int64_t warnings() const;  // every problem but kNone and kNoNewFrame
};

// The last tick's stamps on the pipeline clock (NaN for the stages it did not reach).
struct TickTimes {
  double start_s = 0.0, capture_s = 0.0, received_s = 0.0, cropped_s = 0.0, inferred_s = 0.0,
         posted_s = 0.0, sent_s = 0.0;
};

struct HandPipelineIo {  // not owned; they must outlive the pipeline
  DepthSource* source = nullptr;
  CommandSink* sink = nullptr;
  Clock* clock = nullptr;
  std::FILE* log = stderr;  // warnings; nullptr: quiet
};

class HandPipeline {
 public:
  // Throws Error when a part is missing, the predictor has no function, its input size is not
  // the crop's output size, or the config or the joints are invalid (HandPostprocess).
  HandPipeline(const HandConfig& config, const HandCropOptions& crop, HandPredictor predictor,
               const HandPipelineIo& io);

  // One tick now; its deadline is one period later.
  void step();
  // Ticks on the rate's grid from now until duration_s has passed (infinity: no limit), stop()
  // is called or the source is finished.
  void run(double duration_s);
  // Any thread (a signal handler too); run() returns after the tick in progress, and at once
  // when called again.
  void stop() { stop_requested_ = true; }

  const HandPipelineCounts& counts() const { return counts_; }
  FrameProblem last_problem() const { return last_problem_; }
  const TickTimes& last_times() const { return times_; }
  const HandPostprocess& postprocess() const { return post_; }
  const CropResult& last_crop() const { return crop_; }

  struct Stages {
    DurationSamples capture, crop, inference, post, send, total;
  };
  const Stages& stages() const { return stages_; }
  // The stage table (stage_stats.h) and the counts, for people.
  std::string report() const;

 private:
  void tick(double deadline_s);
  FrameProblem check_frame(double received_s);
  FrameProblem process_frame();
  void send(bool held);
  void log_problem(FrameProblem problem);

  HandConfig config_;
  HandCropOptions crop_options_;
  HandPredictor predictor_;
  HandPipelineIo io_;
  HandPostprocess post_;
  double period_s_;

  // Per-tick working data, allocated once.
  DepthFrame frame_;
  CropResult crop_;
  CropScratch scratch_;
  std::vector<float> raw_;  // (J) the predictor's output
  char detail_[256] = {};   // the current problem's details, for the log

  int64_t tick_ = 0;
  bool started_ = false;
  double first_tick_s_ = 0.0;
  int64_t last_seen_id_ = -1;  // the newest frame checked (accepted or not)
  double last_seen_capture_s_ = 0.0;
  int64_t last_good_id_ = -1;  // the frame of the last command
  double last_good_capture_s_ = 0.0;
  bool has_good_ = false;
  int64_t held_since_good_ = 0;     // ticks held since the last new command
  bool warned_since_good_ = false;  // a warning among them (its recovery is logged)
  FrameProblem last_problem_ = FrameProblem::kNone;
  TickTimes times_;
  HandPipelineCounts counts_;
  Stages stages_;
  std::atomic<bool> stop_requested_{false};
};

}  // namespace transteleop
