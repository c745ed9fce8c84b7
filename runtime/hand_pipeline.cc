#include "runtime/hand_pipeline.h"

#include <cmath>
#include <exception>
#include <iterator>
#include <limits>

#include "core/error.h"

namespace transteleop {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
static_assert(int(FrameProblem::kSourceError) + 1 == kNumFrameProblems);

bool is_warning(FrameProblem p) {
  return p != FrameProblem::kNone && p != FrameProblem::kNoNewFrame;
}

bool all_finite(const cv::Mat& depth) {
  for (int r = 0; r < depth.rows; ++r) {
    const float* row = depth.ptr<float>(r);
    for (int c = 0; c < depth.cols; ++c)
      if (!std::isfinite(row[c])) return false;
  }
  return true;
}

}  // namespace

const char* frame_problem_name(FrameProblem p) {
  // In FrameProblem order.
  static constexpr const char* kNames[] = {"none",
                                           "no new frame",
                                           "stale",
                                           "empty",
                                           "wrong format",
                                           "wrong size",
                                           "non-finite depth",
                                           "out of order",
                                           "no hand",
                                           "predictor error",
                                           "non-finite prediction",
                                           "source error"};
  static_assert(std::size(kNames) == kNumFrameProblems);
  const int i = static_cast<int>(p);
  return i >= 0 && i < kNumFrameProblems ? kNames[i] : "?";
}

int64_t HandPipelineCounts::warnings() const {
  int64_t n = 0;
  for (int p = 0; p < kNumFrameProblems; ++p)
    if (is_warning(FrameProblem(p))) n += problems[p];
  return n;
}

void validate_hand_loop(const HandLoopOptions& o) {
  if (!std::isfinite(o.rate_hz) || o.rate_hz <= 0.0)
    throw Error(str("rate_hz = ", o.rate_hz, ", expected a positive number"));
  if (!std::isfinite(o.stale_after_s) || o.stale_after_s <= 0.0)
    throw Error(str("stale_after_s = ", o.stale_after_s, ", expected a positive number"));
  if (o.stats_capacity == 0) throw Error("stats_capacity = 0, expected at least 1");
}

HandConfig read_hand_config(ConfigReader root) {
  HandConfig c;
  ConfigReader loop = root.section("loop");
  c.loop.rate_hz = loop.get("rate_hz", c.loop.rate_hz);
  c.loop.stale_after_s = loop.get("stale_after_s", c.loop.stale_after_s);
  loop.finish();
  loop.check([&] { validate_hand_loop(c.loop); });
  c.postprocess = read_hand_postprocess_config(root.section("postprocess"));
  root.finish();
  return c;
}

HandPipeline::HandPipeline(const HandConfig& config, const HandCropOptions& crop,
                           HandPredictor predictor, const HandPipelineIo& io)
    : config_(config),
      crop_options_(crop),
      predictor_(std::move(predictor)),
      io_(io),
      post_(config.postprocess, predictor_.joint_names, predictor_.lower_rad, predictor_.upper_rad),
      period_s_(0.0),
      stages_{DurationSamples(config.loop.stats_capacity),
              DurationSamples(config.loop.stats_capacity),
              DurationSamples(config.loop.stats_capacity),
              DurationSamples(config.loop.stats_capacity),
              DurationSamples(config.loop.stats_capacity),
              DurationSamples(config.loop.stats_capacity)} {
  validate_hand_loop(config_.loop);
  validate_hand_crop(crop_options_);
  if (!io_.source || !io_.sink || !io_.clock)
    throw Error("hand pipeline: a depth source, a command sink and a clock are all needed");
  if (!predictor_.predict) throw Error("hand pipeline: the predictor has no function");
  if (predictor_.input_size_px != crop_options_.output_size_px)
    throw Error(str("hand pipeline: the predictor takes ", predictor_.input_size_px, "x",
                    predictor_.input_size_px, " inputs but the crop gives ",
                    crop_options_.output_size_px, "x", crop_options_.output_size_px));
  period_s_ = 1.0 / config_.loop.rate_hz;
  raw_.assign(predictor_.joint_names.size(), 0.0f);
}

void HandPipeline::step() { tick(io_.clock->now() + period_s_); }

void HandPipeline::run(double duration_s) {
  const double t0_s = io_.clock->now();
  int64_t slot = 0;
  while (!stop_requested_) {
    const double slot_s = t0_s + double(slot) * period_s_;
    if (slot_s >= t0_s + duration_s - 1e-9) break;
    io_.clock->sleep_until(slot_s);
    tick(slot_s + period_s_);
    if (io_.source->finished()) break;
    // The next slot not yet begun; the ones an overrun passed over are skipped.
    const double elapsed_slots = (io_.clock->now() - t0_s) / period_s_;
    const int64_t next = std::max<int64_t>(slot + 1, int64_t(std::ceil(elapsed_slots - 1e-9)));
    counts_.skipped_ticks += next - (slot + 1);
    slot = next;
  }
}

FrameProblem HandPipeline::check_frame(double received_s) {
  const cv::Mat& d = frame_.depth_mm;
  const double age_s = received_s - frame_.capture_time_s;
  if (d.empty()) {
    std::snprintf(detail_, sizeof detail_, "no depth data");
    return FrameProblem::kEmpty;
  }
  if (d.type() != CV_16UC1 && d.type() != CV_32FC1) {
    std::snprintf(detail_, sizeof detail_, "%s, expected CV_16UC1 or CV_32FC1 (mm)",
                  cv::typeToString(d.type()).c_str());
    return FrameProblem::kWrongFormat;
  }
  const cv::Size want = io_.source->frame_size();
  if (d.cols != want.width || d.rows != want.height) {
    std::snprintf(detail_, sizeof detail_, "%dx%d, expected %dx%d", d.cols, d.rows, want.width,
                  want.height);
    return FrameProblem::kWrongSize;
  }
  if (d.type() == CV_32FC1 && !all_finite(d)) {
    std::snprintf(detail_, sizeof detail_, "NaN or infinite depth (no reading must be 0)");
    return FrameProblem::kNonFinite;
  }
  if (!std::isfinite(frame_.capture_time_s) ||
      (has_good_ && !(frame_.capture_time_s > last_good_capture_s_))) {
    std::snprintf(detail_, sizeof detail_, "captured at %.3f s, not after the last frame's %.3f s",
                  frame_.capture_time_s, last_good_capture_s_);
    return FrameProblem::kOutOfOrder;
  }
  if (age_s > config_.loop.stale_after_s) {
    std::snprintf(detail_, sizeof detail_, "%.0f ms old (limit %.0f ms)", 1e3 * age_s,
                  1e3 * config_.loop.stale_after_s);
    return FrameProblem::kStale;
  }
  return FrameProblem::kNone;
}

FrameProblem HandPipeline::process_frame() {
  // Crop.
  crop_hand(frame_.depth_mm, {0, 0}, crop_options_, &crop_, &scratch_);
  times_.cropped_s = io_.clock->now();
  stages_.crop.add(times_.cropped_s - times_.received_s);
  if (!crop_.found) {
    std::snprintf(detail_, sizeof detail_, "%s", crop_.failure.c_str());
    return FrameProblem::kNoHand;
  }
  // Infer; unwritten outputs stay NaN and are rejected below.
  TT_CHECK(crop_.image.isContinuous() && crop_.image.rows == predictor_.input_size_px);
  std::fill(raw_.begin(), raw_.end(), std::numeric_limits<float>::quiet_NaN());
  try {
    predictor_.predict(crop_.image.ptr<float>(0), raw_.data());
  } catch (const std::exception& e) {
    times_.inferred_s = io_.clock->now();
    std::snprintf(detail_, sizeof detail_, "%s", e.what());
    return FrameProblem::kPredictorError;
  }
  times_.inferred_s = io_.clock->now();
  stages_.inference.add(times_.inferred_s - times_.cropped_s);
  // Post-process.
  const bool ok = post_.process(raw_.data(), frame_.capture_time_s);
  times_.posted_s = io_.clock->now();
  stages_.post.add(times_.posted_s - times_.inferred_s);
  if (!ok) {
    std::snprintf(detail_, sizeof detail_, "the network gave a NaN or infinite joint angle");
    return FrameProblem::kBadPrediction;
  }
  return FrameProblem::kNone;
}

void HandPipeline::send(bool held) {
  const double start_s = io_.clock->now();
  HandCommand c;
  c.tick = tick_;
  c.frame_id = last_good_id_;
  c.capture_time_s = last_good_capture_s_;
  c.send_time_s = start_s;
  c.held = held;
  c.joint_names = post_.joint_names();
  c.joints_rad = post_.command_rad();
  io_.sink->send(c);
  times_.sent_s = io_.clock->now();
  stages_.send.add(times_.sent_s - start_s);
}

void HandPipeline::log_problem(FrameProblem problem) {
  if (!io_.log) return;
  if (problem == FrameProblem::kNone) {
    if (warned_since_good_)
      std::fprintf(io_.log,
                   "hand pipeline: tick %lld, frame %lld: commands again after %lld held ticks\n",
                   static_cast<long long>(tick_), static_cast<long long>(frame_.frame_id),
                   static_cast<long long>(held_since_good_));
    return;
  }
  if (!is_warning(problem) || problem == last_problem_) return;
  std::fprintf(io_.log,
               "warning: hand pipeline: tick %lld, frame %lld rejected (%s: %s); %s "
               "[%lld %s so far]\n",
               static_cast<long long>(tick_), static_cast<long long>(frame_.frame_id),
               frame_problem_name(problem), detail_,
               post_.has_command() ? "holding the last command" : "no command yet",
               static_cast<long long>(counts_.count(problem)), frame_problem_name(problem));
}

void HandPipeline::tick(double deadline_s) {
  times_ = TickTimes{.start_s = io_.clock->now(),
                     .capture_s = kNaN,
                     .received_s = kNaN,
                     .cropped_s = kNaN,
                     .inferred_s = kNaN,
                     .posted_s = kNaN,
                     .sent_s = kNaN};
  if (!started_) {
    started_ = true;
    first_tick_s_ = times_.start_s;
  }
  detail_[0] = '\0';

  // 1. Poll the source.
  FrameProblem problem = FrameProblem::kNone;
  bool got = false;
  try {
    got = io_.source->latest(times_.start_s, &frame_);
  } catch (const std::exception& e) {
    std::snprintf(detail_, sizeof detail_, "%s", e.what());
    problem = FrameProblem::kSourceError;
  }
  times_.received_s = io_.clock->now();

  if (problem == FrameProblem::kNone) {
    if (!got || frame_.frame_id == last_seen_id_) {
      // 2a. Nothing newer: stale once the newest frame seen (or the start) is too old.
      const double since_s =
          times_.received_s - (last_seen_id_ >= 0 ? last_seen_capture_s_ : first_tick_s_);
      problem =
          since_s > config_.loop.stale_after_s ? FrameProblem::kStale : FrameProblem::kNoNewFrame;
      if (problem == FrameProblem::kStale)
        std::snprintf(detail_, sizeof detail_, "no new frame for %.0f ms (limit %.0f ms)",
                      1e3 * since_s, 1e3 * config_.loop.stale_after_s);
    } else {
      // 2b. A new frame: check it, then 3.-5. crop, infer, post-process.
      last_seen_id_ = frame_.frame_id;
      last_seen_capture_s_ = frame_.capture_time_s;
      times_.capture_s = frame_.capture_time_s;
      stages_.capture.add(times_.received_s - frame_.capture_time_s);
      problem = check_frame(times_.received_s);
      if (problem == FrameProblem::kNone) problem = process_frame();
    }
  }

  ++counts_.problems[static_cast<int>(problem)];
  if (problem == FrameProblem::kNone) {
    has_good_ = true;
    last_good_id_ = frame_.frame_id;
    last_good_capture_s_ = frame_.capture_time_s;
    log_problem(problem);
    send(false);
    ++counts_.new_commands;
    stages_.total.add(times_.sent_s - frame_.capture_time_s);
    held_since_good_ = 0;
    warned_since_good_ = false;
  } else {
    log_problem(problem);
    warned_since_good_ |= is_warning(problem);
    if (post_.has_command()) {
      send(true);
      ++counts_.held_commands;
    } else {
      ++counts_.no_command;
    }
    ++held_since_good_;
  }
  last_problem_ = problem;
  const double end_s = std::isnan(times_.sent_s) ? io_.clock->now() : times_.sent_s;
  if (end_s > deadline_s) ++counts_.deadline_misses;
  ++counts_.ticks;
  ++tick_;
}

std::string HandPipeline::report() const {
  std::string out = format_stage_table({{"capture (frame age)", summarize(stages_.capture)},
                                        {"crop", summarize(stages_.crop)},
                                        {"inference", summarize(stages_.inference)},
                                        {"post-processing", summarize(stages_.post)},
                                        {"send", summarize(stages_.send)},
                                        {"total (capture->send)", summarize(stages_.total)}});
  const HandPipelineCounts& c = counts_;
  out +=
      str("ticks ", c.ticks, " at ", config_.loop.rate_hz, " Hz: ", c.new_commands,
          " new commands, ", c.held_commands, " held, ", c.no_command, " without a command yet; ",
          c.deadline_misses, " deadline misses, ", c.skipped_ticks, " skipped ticks\n");
  std::string rejected;
  for (int p = int(FrameProblem::kStale); p < kNumFrameProblems; ++p) {
    if (c.problems[p] == 0) continue;
    if (!rejected.empty()) rejected += ", ";
    rejected += str(frame_problem_name(FrameProblem(p)), " ", c.problems[p]);
  }
  out += "warnings (held ticks): ";
  out += rejected.empty() ? std::string("none") : rejected;
  out += str("; ticks without a newer frame ", c.count(FrameProblem::kNoNewFrame), "\n");
  return out;
}

}  // namespace transteleop
