#include "runtime/hand_pipeline.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "core/error.h"
#include "render/depth_png.h"
#include "tests/core/error_text.h"
#include "tests/core/shipped_configs.h"
#include "tests/core/temp_dir.h"
#include "tests/render/human_hand_test_support.h"
#include "tests/runtime/runtime_test_support.h"

namespace transteleop {
namespace {

using testing::coverage_joints;
using testing::coverage_predictor;
using testing::error_of;
using testing::moving_disc_frame;
using testing::ShadowJoints;

// Everything a test pipeline needs; the log goes to a temporary file the test can read.
struct Rig {
  ManualClock clock{100.0};
  MemorySink sink;
  std::FILE* log = std::tmpfile();
  HandConfig config;
  HandCropOptions crop;
  ~Rig() { std::fclose(log); }

  std::unique_ptr<HandPipeline> pipeline(DepthSource* source,
                                         HandPredictor predictor = coverage_predictor()) {
    return std::make_unique<HandPipeline>(
        config, crop, std::move(predictor),
        HandPipelineIo{.source = source, .sink = &sink, .clock = &clock, .log = log});
  }
  std::string log_text() {
    std::fflush(log);
    std::rewind(log);
    std::string text;
    char buffer[512];
    while (size_t n = std::fread(buffer, 1, sizeof buffer, log)) text.append(buffer, n);
    return text;
  }
};

void write_frames(const TempDir& dir, const std::vector<cv::Mat_<uint16_t>>& frames) {
  for (size_t k = 0; k < frames.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "f%03zu.png", k);
    write_depth_png_u16((dir / name).string(), frames[k]);
  }
}

std::vector<cv::Mat_<uint16_t>> moving_frames(int n) {
  std::vector<cv::Mat_<uint16_t>> frames;
  for (int k = 0; k < n; ++k) frames.push_back(moving_disc_frame(k));
  return frames;
}

// The whitespace-separated fields of the report's line that starts with `stage`.
std::vector<std::string> table_row(const std::string& report, const std::string& stage) {
  std::istringstream lines(report);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind(stage, 0) != 0) continue;
    std::istringstream fields(line);
    std::vector<std::string> out;
    for (std::string f; fields >> f;) out.push_back(f);
    return out;
  }
  return {};
}

// What the pipeline should send for these frames captured at these times, computed apart from
// it: crop_hand, the stand-in network, a post-processor of the same config.
std::vector<std::vector<double>> independent_commands(const std::vector<cv::Mat>& frames,
                                                      const std::vector<double>& capture_s,
                                                      const HandConfig& config,
                                                      const HandCropOptions& crop) {
  const ShadowJoints s;
  HandPostprocess post(config.postprocess, s.names, s.lower, s.upper);
  std::vector<std::vector<double>> out;
  std::vector<float> raw(s.names.size());
  for (size_t k = 0; k < frames.size(); ++k) {
    const CropResult c = crop_hand(frames[k], crop);
    EXPECT_TRUE(c.found) << c.failure;
    coverage_joints(c.image.ptr<float>(0), 96, s, raw.data());
    EXPECT_TRUE(post.process(raw.data(), capture_s[k]));
    out.push_back(post.command_rad());
  }
  return out;
}

void expect_joints_near(const std::vector<double>& got, const std::vector<double>& want,
                        const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (size_t j = 0; j < got.size(); ++j)
    EXPECT_NEAR(got[j], want[j], 1e-12) << what << " joint " << j;
}

TEST(HandPipelineTest, SendsThePostProcessedPredictionOfEveryFrame) {
  TempDir dir;
  write_frames(dir, moving_frames(5));
  Rig rig;
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 10.0});
  auto pipeline = rig.pipeline(&source);
  pipeline->run(INFINITY);  // until the directory is played

  // Ticks at 100.0 .. 100.4 take frames 0..4; at 100.5 the play is over: the last command holds.
  ASSERT_EQ(rig.sink.sent.size(), 6u);
  std::vector<cv::Mat> frames;
  std::vector<double> times;
  for (int k = 0; k < 5; ++k)
    frames.push_back(moving_disc_frame(k)), times.push_back(100.0 + k / 10.0);
  const auto want = independent_commands(frames, times, rig.config, rig.crop);
  for (int k = 0; k < 5; ++k) {
    const MemorySink::Sent& c = rig.sink.sent[k];
    EXPECT_EQ(c.tick, k);
    EXPECT_EQ(c.frame_id, k);
    EXPECT_FALSE(c.held);
    EXPECT_NEAR(c.capture_time_s, times[k], 1e-9);
    EXPECT_NEAR(c.send_time_s, times[k], 1e-9);
    expect_joints_near(c.joints_rad, want[k], str("command ", k));
  }
  EXPECT_TRUE(rig.sink.sent[5].held);
  EXPECT_EQ(rig.sink.sent[5].frame_id, 4);
  EXPECT_EQ(rig.sink.sent[5].joints_rad, rig.sink.sent[4].joints_rad);
  const HandPipelineCounts& n = pipeline->counts();
  EXPECT_EQ(n.ticks, 6);
  EXPECT_EQ(n.new_commands, 5);
  EXPECT_EQ(n.held_commands, 1);
  EXPECT_EQ(n.warnings(), 0);
  EXPECT_EQ(n.deadline_misses, 0);
  EXPECT_EQ(rig.log_text(), "");
}

TEST(HandPipelineTest, TakesTheNewestFrameOfAFasterSource) {
  TempDir dir;
  write_frames(dir, moving_frames(9));
  Rig rig;
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 30.0});
  auto pipeline = rig.pipeline(&source);
  pipeline->run(0.3);
  ASSERT_EQ(rig.sink.sent.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(rig.sink.sent[i].frame_id, 3 * i);
  EXPECT_EQ(pipeline->counts().new_commands, 3);
}

TEST(HandPipelineTest, NoFrameFor300MsIsStaleAndTheLastCommandHolds) {
  TempDir dir;
  write_frames(dir, moving_frames(3));
  Rig rig;
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 10.0});
  auto pipeline = rig.pipeline(&source);
  // Frames at +0.0, +0.1, +0.2; after that the newest frame ages: 150 and 250 ms (holding
  // quietly, as for a slow source), then 350 and 450 ms: stale.
  const double at[] = {0.0, 0.1, 0.2, 0.35, 0.45, 0.55, 0.65};
  const FrameProblem want[] = {FrameProblem::kNone,       FrameProblem::kNone,
                               FrameProblem::kNone,       FrameProblem::kNoNewFrame,
                               FrameProblem::kNoNewFrame, FrameProblem::kStale,
                               FrameProblem::kStale};
  for (int i = 0; i < 7; ++i) {
    rig.clock.set(100.0 + at[i]);
    pipeline->step();
    EXPECT_EQ(pipeline->last_problem(), want[i])
        << "tick " << i << ": " << frame_problem_name(pipeline->last_problem());
  }
  ASSERT_EQ(rig.sink.sent.size(), 7u);
  for (int i = 3; i < 7; ++i) {
    EXPECT_TRUE(rig.sink.sent[i].held);
    EXPECT_EQ(rig.sink.sent[i].frame_id, 2);
    EXPECT_EQ(rig.sink.sent[i].joints_rad, rig.sink.sent[2].joints_rad);
  }
  EXPECT_EQ(pipeline->counts().count(FrameProblem::kStale), 2);
  EXPECT_EQ(pipeline->counts().warnings(), 2);
  // One warning for the run of stale ticks, saying what it holds.
  const std::string log = rig.log_text();
  EXPECT_NE(log.find("stale: no new frame for 350 ms (limit 300 ms)); holding the last command"),
            std::string::npos)
      << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
}

TEST(HandPipelineTest, NaNEmptyAndWrongFormatFramesAreCountedAndTheCommandHolds) {
  Rig rig;
  PushedFrameSource source({640, 480}, "test frames");
  auto pipeline = rig.pipeline(&source);
  cv::Mat1f nan_frame;
  moving_disc_frame(1).convertTo(nan_frame, CV_32F);
  nan_frame(200, 300) = std::nanf("");
  cv::Mat1f float_frame;
  moving_disc_frame(2).convertTo(float_frame, CV_32F);
  const std::vector<cv::Mat> frames = {moving_disc_frame(0), nan_frame, cv::Mat(),
                                       cv::Mat1b(480, 640, uchar(50)), float_frame};
  const FrameProblem want[] = {FrameProblem::kNone, FrameProblem::kNonFinite, FrameProblem::kEmpty,
                               FrameProblem::kWrongFormat, FrameProblem::kNone};
  for (int i = 0; i < 5; ++i) {
    rig.clock.set(100.0 + 0.1 * i);
    source.push({.depth_mm = frames[i], .capture_time_s = rig.clock.now()});
    pipeline->step();
    EXPECT_EQ(pipeline->last_problem(), want[i])
        << "tick " << i << ": " << frame_problem_name(pipeline->last_problem());
  }
  ASSERT_EQ(rig.sink.sent.size(), 5u);
  for (int i = 1; i <= 3; ++i) {
    EXPECT_TRUE(rig.sink.sent[i].held);
    EXPECT_EQ(rig.sink.sent[i].joints_rad, rig.sink.sent[0].joints_rad);
  }
  // A float frame in mm is a frame like any other: the next command comes from it.
  EXPECT_FALSE(rig.sink.sent[4].held);
  EXPECT_EQ(rig.sink.sent[4].frame_id, 4);
  const auto want_last = independent_commands(
      {frames[0], frames[4]}, {rig.sink.sent[0].capture_time_s, rig.sink.sent[4].capture_time_s},
      rig.config, rig.crop);
  expect_joints_near(rig.sink.sent[4].joints_rad, want_last[1], "float frame");
  const HandPipelineCounts& n = pipeline->counts();
  EXPECT_EQ(n.count(FrameProblem::kNonFinite), 1);
  EXPECT_EQ(n.count(FrameProblem::kEmpty), 1);
  EXPECT_EQ(n.count(FrameProblem::kWrongFormat), 1);
  EXPECT_EQ(n.warnings(), 3);
  const std::string log = rig.log_text();
  EXPECT_NE(log.find("frame 1 rejected (non-finite depth"), std::string::npos) << log;
  EXPECT_NE(log.find("frame 2 rejected (empty"), std::string::npos) << log;
  EXPECT_NE(log.find("frame 3 rejected (wrong format"), std::string::npos) << log;
  EXPECT_NE(log.find("commands again after 3 held ticks"), std::string::npos) << log;
}

TEST(HandPipelineTest, WrongSizeFrameAndFrameWithoutAHandInADirectoryHold) {
  TempDir dir;
  write_frames(dir, {moving_disc_frame(0), moving_disc_frame(1, {320, 240}),
                     cv::Mat_<uint16_t>(480, 640, uint16_t(0)), moving_disc_frame(3)});
  Rig rig;
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 10.0});
  auto pipeline = rig.pipeline(&source);
  pipeline->run(0.4);
  ASSERT_EQ(rig.sink.sent.size(), 4u);
  EXPECT_TRUE(rig.sink.sent[1].held);
  EXPECT_TRUE(rig.sink.sent[2].held);
  EXPECT_FALSE(rig.sink.sent[3].held);
  EXPECT_EQ(rig.sink.sent[2].joints_rad, rig.sink.sent[0].joints_rad);
  EXPECT_EQ(pipeline->counts().count(FrameProblem::kWrongSize), 1);
  EXPECT_EQ(pipeline->counts().count(FrameProblem::kNoHand), 1);
  const std::string log = rig.log_text();
  EXPECT_NE(log.find("wrong size: 320x240, expected 640x480"), std::string::npos) << log;
  EXPECT_NE(log.find("no hand"), std::string::npos) << log;
}

TEST(HandPipelineTest, NothingIsSentBeforeTheFirstGoodFrame) {
  Rig rig;
  PushedFrameSource source({640, 480}, "test frames");
  auto pipeline = rig.pipeline(&source);
  for (int i = 0; i < 5; ++i) {
    rig.clock.set(100.0 + 0.1 * i);
    pipeline->step();
  }
  EXPECT_TRUE(rig.sink.sent.empty());
  EXPECT_EQ(pipeline->counts().no_command, 5);
  EXPECT_EQ(pipeline->counts().count(FrameProblem::kNoNewFrame), 4);  // up to 300 ms after start
  EXPECT_EQ(pipeline->counts().count(FrameProblem::kStale), 1);
  EXPECT_NE(rig.log_text().find("no command yet"), std::string::npos);
  rig.clock.set(100.5);
  source.push({.depth_mm = moving_disc_frame(0), .capture_time_s = 100.5});
  pipeline->step();
  ASSERT_EQ(rig.sink.sent.size(), 1u);
  EXPECT_FALSE(rig.sink.sent[0].held);
}

TEST(HandPipelineTest, OldOrOutOfOrderFramesAreRejected) {
  Rig rig;
  PushedFrameSource source({640, 480}, "test frames");
  auto pipeline = rig.pipeline(&source);
  rig.clock.set(101.0);
  source.push({.depth_mm = moving_disc_frame(0), .capture_time_s = 101.0});
  pipeline->step();
  source.push({.depth_mm = moving_disc_frame(1), .capture_time_s = 100.9});  // before the last
  rig.clock.set(101.1);
  pipeline->step();
  EXPECT_EQ(pipeline->last_problem(), FrameProblem::kOutOfOrder);
  source.push({.depth_mm = moving_disc_frame(2), .capture_time_s = 101.15});
  rig.clock.set(101.5);  // delivered 350 ms after its capture
  pipeline->step();
  EXPECT_EQ(pipeline->last_problem(), FrameProblem::kStale);
  ASSERT_EQ(rig.sink.sent.size(), 3u);
  EXPECT_EQ(rig.sink.sent[2].joints_rad, rig.sink.sent[0].joints_rad);
}

TEST(HandPipelineTest, BadPredictionsAreCountedAndTheCommandHolds) {
  TempDir dir;
  write_frames(dir, moving_frames(4));
  Rig rig;
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 10.0});
  auto pipeline = rig.pipeline(&source, coverage_predictor([](int64_t call, float* joints) {
    if (call == 1) joints[7] = std::nanf("");
    if (call == 2) throw Error("engine: out of memory");
  }));
  pipeline->run(0.4);
  ASSERT_EQ(rig.sink.sent.size(), 4u);
  EXPECT_TRUE(rig.sink.sent[1].held);
  EXPECT_TRUE(rig.sink.sent[2].held);
  EXPECT_FALSE(rig.sink.sent[3].held);
  EXPECT_EQ(pipeline->counts().count(FrameProblem::kBadPrediction), 1);
  EXPECT_EQ(pipeline->counts().count(FrameProblem::kPredictorError), 1);
  EXPECT_NE(rig.log_text().find("predictor error: engine: out of memory"), std::string::npos)
      << rig.log_text();
}

TEST(HandPipelineTest, ReportsMedianAndP99PerStage) {
  TempDir dir;
  write_frames(dir, moving_frames(1));
  Rig rig;
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 10.0, .loop = true});
  // The network takes 10 ms, twice 50 ms: of 100 inferences the median is 10 ms and the p99
  // (the 99th smallest) 50 ms.
  auto pipeline = rig.pipeline(&source, coverage_predictor([&](int64_t call, float*) {
    rig.clock.advance(call == 10 || call == 20 ? 0.050 : 0.010);
  }));
  pipeline->run(10.0);
  ASSERT_EQ(pipeline->counts().ticks, 100);
  EXPECT_EQ(pipeline->counts().new_commands, 100);
  EXPECT_EQ(pipeline->counts().deadline_misses, 0);
  const DurationSummary inference = summarize(pipeline->stages().inference);
  EXPECT_EQ(inference.count, 100);
  EXPECT_NEAR(inference.median_s, 0.010, 1e-9);
  EXPECT_NEAR(inference.p99_s, 0.050, 1e-9);
  EXPECT_NEAR(inference.max_s, 0.050, 1e-9);
  // The manual clock stands still elsewhere: the frame is sent as soon as it is inferred.
  const DurationSummary total = summarize(pipeline->stages().total);
  EXPECT_NEAR(total.median_s, 0.010, 1e-9);
  EXPECT_NEAR(summarize(pipeline->stages().crop).max_s, 0.0, 1e-12);
  const std::string report = pipeline->report();
  EXPECT_NE(report.find("median ms"), std::string::npos) << report;
  EXPECT_EQ(table_row(report, "inference"),
            (std::vector<std::string>{"inference", "100", "10.00", "50.00", "50.00"}))
      << report;
  EXPECT_EQ(table_row(report, "total").at(3), "10.00") << report;
  EXPECT_NE(report.find("ticks 100 at 10 Hz: 100 new commands, 0 held"), std::string::npos)
      << report;
  EXPECT_NE(report.find("0 deadline misses"), std::string::npos) << report;
  EXPECT_NE(report.find("warnings (held ticks): none"), std::string::npos) << report;
}

TEST(HandPipelineTest, AnOverrunMissesItsDeadlineAndSkipsASlot) {
  TempDir dir;
  write_frames(dir, moving_frames(1));
  Rig rig;
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 10.0, .loop = true});
  auto pipeline = rig.pipeline(&source, coverage_predictor([&](int64_t call, float*) {
    rig.clock.advance(call == 5 ? 0.150 : 0.010);
  }));
  pipeline->run(1.0);
  // Tick 5 starts at +0.5 and sends at +0.65, past its deadline +0.6; the slot at +0.6 is gone,
  // the next tick runs at +0.7.
  EXPECT_EQ(pipeline->counts().deadline_misses, 1);
  EXPECT_EQ(pipeline->counts().skipped_ticks, 1);
  EXPECT_EQ(pipeline->counts().ticks, 9);
  ASSERT_EQ(rig.sink.sent.size(), 9u);
  EXPECT_NEAR(rig.sink.sent[6].capture_time_s, 100.7, 1e-9);
  EXPECT_NE(pipeline->report().find("1 deadline misses, 1 skipped ticks"), std::string::npos)
      << pipeline->report();
}

// Stops the pipeline it feeds after `after` commands.
class StoppingSink : public CommandSink {
 public:
  explicit StoppingSink(int after) : after_(after) {}
  HandPipeline* pipeline = nullptr;
  int sent = 0;
  void send(const HandCommand&) override {
    if (++sent == after_) pipeline->stop();
  }

 private:
  int after_;
};

TEST(HandPipelineTest, RunEndsOnStop) {
  TempDir dir;
  write_frames(dir, moving_frames(2));
  ManualClock clock(5.0);
  StoppingSink sink(3);
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 10.0, .loop = true});
  HandPipeline pipeline(HandConfig{}, HandCropOptions{}, coverage_predictor(),
                        {.source = &source, .sink = &sink, .clock = &clock, .log = nullptr});
  sink.pipeline = &pipeline;
  pipeline.run(INFINITY);
  EXPECT_EQ(sink.sent, 3);
  EXPECT_EQ(pipeline.counts().ticks, 3);
}

TEST(HandPipelineTest, RealClockTicksAtTheRate) {
  TempDir dir;
  write_frames(dir, moving_frames(1));
  SteadyClock clock;
  MemorySink sink;
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 20.0, .loop = true});
  HandPipeline pipeline(HandConfig{}, HandCropOptions{}, coverage_predictor(),
                        {.source = &source, .sink = &sink, .clock = &clock, .log = nullptr});
  const double t0 = clock.now();
  pipeline.run(0.35);
  // Four slots (a tick overrunning its slot on a loaded machine skips the next one); tick i
  // never starts before its slot, t0 + 0.1 i.
  EXPECT_EQ(int64_t(sink.sent.size()) + pipeline.counts().skipped_ticks, 4);
  for (size_t i = 0; i < sink.sent.size(); ++i)
    EXPECT_GE(sink.sent[i].send_time_s, t0 + 0.1 * double(i) - 1e-6) << i;
  EXPECT_GE(clock.now() - t0, 0.3);
}

TEST(HandPipelineTest, SyntheticHandEndToEnd) {
  const std::string mesh = testing_support::generic_hand_path(HandSide::kRight);
  ASSERT_TRUE(std::filesystem::exists(mesh)) << mesh << " is missing: run scripts/setup.sh";
  Rig rig;
  SyntheticHandSource source({.rate_hz = 30.0, .motion = {.period_s = 2.0, .seed = 4}});
  auto pipeline = rig.pipeline(&source);
  pipeline->run(2.0);  // one open -> closed -> open cycle
  ASSERT_EQ(pipeline->counts().ticks, 20);
  EXPECT_EQ(pipeline->counts().new_commands, 20) << pipeline->report() << rig.log_text();
  EXPECT_EQ(pipeline->counts().warnings(), 0) << rig.log_text();
  const HandPostprocess& post = pipeline->postprocess();
  const int ff3 = ShadowJoints().index("rh_FFJ3");
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < rig.sink.sent.size(); ++i) {
    const std::vector<double>& q = rig.sink.sent[i].joints_rad;
    for (int j = 0; j < post.joints(); ++j) {
      EXPECT_GE(q[j], post.lower_rad()[j]);
      EXPECT_LE(q[j], post.upper_rad()[j]);
      if (i > 0) {
        EXPECT_LE(std::abs(q[j] - rig.sink.sent[i - 1].joints_rad[j]), 0.2 + 1e-12);
      }
    }
    for (const auto& [j1, j2] : post.coupled_indices()) EXPECT_LE(q[j1], q[j2]);
    lo = std::min(lo, q[ff3]);
    hi = std::max(hi, q[ff3]);
  }
  // The hand opens and closes, so the stand-in network's output moves.
  EXPECT_GT(hi - lo, 0.05) << "rh_FFJ3 stayed in [" << lo << ", " << hi << "]";
}

TEST(HandPipelineTest, RejectsPartsThatDoNotFit) {
  Rig rig;
  PushedFrameSource source({640, 480}, "test frames");
  HandPredictor p = coverage_predictor();
  p.input_size_px = 64;
  EXPECT_NE(
      error_of([&] { rig.pipeline(&source, p); }).find("64x64 inputs but the crop gives 96x96"),
      std::string::npos);
  p = coverage_predictor();
  p.predict = nullptr;
  EXPECT_NE(error_of([&] { rig.pipeline(&source, p); }).find("no function"), std::string::npos);
  EXPECT_NE(error_of([&] {
              HandPipeline(HandConfig{}, HandCropOptions{}, coverage_predictor(),
                           {.source = &source, .sink = nullptr, .clock = &rig.clock});
            }).find("command sink"),
            std::string::npos);
}

// ---- The JSON-lines sink ----

TEST(JsonLinesSinkTest, OneObjectALineWithTheJointsByName) {
  std::FILE* out = std::tmpfile();
  JsonLinesSink sink(out);
  const std::vector<std::string> names = {"rh_FFJ4", "rh_FFJ3"};
  const std::vector<double> q = {0.125, -0.5};
  sink.send({.tick = 7,
             .frame_id = 21,
             .capture_time_s = 1.5,
             .send_time_s = 1.52,
             .held = true,
             .joint_names = names,
             .joints_rad = q});
  sink.send({.tick = 8,
             .frame_id = 24,
             .capture_time_s = 1.6,
             .send_time_s = 1.62,
             .held = false,
             .joint_names = names,
             .joints_rad = q});
  std::rewind(out);
  char line[512];
  ASSERT_NE(std::fgets(line, sizeof line, out), nullptr);
  const YAML::Node first = YAML::Load(line);  // JSON is YAML
  EXPECT_EQ(first["tick"].as<int>(), 7);
  EXPECT_EQ(first["frame_id"].as<int>(), 21);
  EXPECT_DOUBLE_EQ(first["capture_time_s"].as<double>(), 1.5);
  EXPECT_DOUBLE_EQ(first["send_time_s"].as<double>(), 1.52);
  EXPECT_TRUE(first["held"].as<bool>());
  EXPECT_DOUBLE_EQ(first["joints_rad"]["rh_FFJ4"].as<double>(), 0.125);
  EXPECT_DOUBLE_EQ(first["joints_rad"]["rh_FFJ3"].as<double>(), -0.5);
  ASSERT_NE(std::fgets(line, sizeof line, out), nullptr);
  EXPECT_FALSE(YAML::Load(line)["held"].as<bool>());
  EXPECT_EQ(std::fgets(line, sizeof line, out), nullptr);
  std::fclose(out);
}

// ---- configs/runtime/hand.yaml ----

TEST(HandConfigTest, ShippedConfigsReadAndHandYamlSpellsOutTheDefaults) {
  for (const std::string& path : testing::shipped_configs("runtime")) {
    SCOPED_TRACE(path);
    try {
      const HandConfig c = read_hand_config(ConfigReader::load(path));
      EXPECT_GT(c.loop.rate_hz, 0.0);
      if (testing::config_name(path) == "hand.yaml") {
        const HandConfig d;
        EXPECT_EQ(c.loop.rate_hz, d.loop.rate_hz);
        EXPECT_EQ(c.loop.stale_after_s, d.loop.stale_after_s);
        EXPECT_EQ(c.postprocess.one_euro.enabled, d.postprocess.one_euro.enabled);
        EXPECT_EQ(c.postprocess.one_euro.min_cutoff_hz, d.postprocess.one_euro.min_cutoff_hz);
        EXPECT_EQ(c.postprocess.one_euro.beta, d.postprocess.one_euro.beta);
        EXPECT_EQ(c.postprocess.one_euro.d_cutoff_hz, d.postprocess.one_euro.d_cutoff_hz);
        EXPECT_EQ(c.postprocess.coupling, d.postprocess.coupling);
        EXPECT_EQ(c.postprocess.coupled_j1_j2, d.postprocess.coupled_j1_j2);
        EXPECT_EQ(c.postprocess.max_step_rad, d.postprocess.max_step_rad);
      }
    } catch (const Error& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

TEST(HandConfigTest, RejectsBadLoopValuesNamingThem) {
  auto read = [](const std::string& yaml) {
    return error_of([&] { read_hand_config(ConfigReader::parse(yaml, "hand test.yaml")); });
  };
  EXPECT_NE(read("loop: {rate_hz: 0}\n").find("rate_hz = 0"), std::string::npos);
  EXPECT_NE(read("loop: {stale_after: 0.3}\n").find("stale_after_s"), std::string::npos);
  const std::string e = read("postprocess: {one_euro: {beta: -2}}\n");
  EXPECT_NE(e.find("hand test.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("beta = -2"), std::string::npos) << e;
  EXPECT_NE(read("pipeline: {}\n").find("'pipeline'"), std::string::npos);
}

}  // namespace
}  // namespace transteleop
