// transteleop hand --model model.ttm [--source synthetic|DIR] [--seconds S]: the hand teleop
// pipeline (runtime/hand_pipeline.h) at 10 Hz on the runtime engine, printing the commands and,
// at the end, the per-stage latency table.
#include <cstdio>
#include <limits>
#include <memory>
#include <thread>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/stop_signals.h"
#include "core/error.h"
#include "runtime/clock.h"
#include "runtime/depth_source.h"
#include "runtime/engine.h"
#include "runtime/hand_command.h"
#include "runtime/hand_pipeline.h"
#include "runtime/model_file.h"

namespace transteleop {

namespace {

// Every `every`-th command as one line for people: tick, frame, held, the joints in degrees.
class PrintSink : public CommandSink {
 public:
  explicit PrintSink(int every) : every_(every < 1 ? 1 : every) {}
  void send(const HandCommand& c) override {
    if (c.tick % every_) return;
    std::printf("t %6.2f s  tick %4lld  frame %5lld%s ", c.send_time_s, static_cast<long long>(c.tick),
                static_cast<long long>(c.frame_id), c.held ? "  HELD" : "      ");
    for (size_t j = 0; j < c.joints_rad.size(); ++j) {
      std::string name = c.joint_names[j];
      if (name.rfind("rh_", 0) == 0) name = name.substr(3);
      std::printf(" %s %.0f", name.c_str(), c.joints_rad[j] * 57.29577951308232);
    }
    std::printf("\n");
    std::fflush(stdout);
  }

 private:
  int every_;
};

}  // namespace

int run_hand_command(int argc, char** argv) {
  ArgParser p("transteleop hand",
              "The hand teleop pipeline: depth frames -> crop -> network -> post-processing\n"
              "(configs/runtime/hand.yaml: One-Euro filter, limits, J1 <= J2 coupling, step cap)\n"
              "-> hand command at 10 Hz. A missing, stale (300 ms), empty, NaN or wrong-size frame\n"
              "holds the last safe command. Prints the commands (joints in degrees; --json: one\n"
              "object a line in rad) and, at the end, median and p99 latency per stage.");
  p.option("model", "MODEL.ttm", "the exported model (transteleop export)");
  p.option("source", "synthetic|DIR", "a rendered scripted hand motion, or a directory of 16-bit "
           "depth PNGs played in name order", "synthetic");
  p.option("source-rate", "HZ", "the source's frame rate (the SR300's is 30)", "30");
  p.flag("loop", "play a PNG directory again from the start when it ends");
  p.option("seconds", "S", "how long to run (0: until Ctrl-C or the source ends)", "10");
  p.option("config", "YAML", "the pipeline config (default: the built-in one, which "
           "configs/runtime/hand.yaml spells out)");
  p.option("threads", "N", "engine threads", "1");
  p.option("print-every", "N", "print every N-th command (without --json)", "5");
  p.flag("json", "every command as one JSON object a line on stdout (the report goes to stderr)");
  p.epilog("Example:\n  transteleop hand --model out/demo/model.ttm --source synthetic --seconds 10\n");
  if (!p.parse(argc, argv)) return p.exit_code();
  if (!p.has("model")) throw Error("--model MODEL.ttm is required");
  StopSignals signals;

  HandConfig config;
  if (p.has("config")) config = read_hand_config(ConfigReader::load(p.get("config")));
  auto engine = std::make_unique<InferenceEngine>(read_model_file(p.get("model")),
                                                  EngineOptions{.threads = p.get_int("threads")});
  const InferenceModel& m = engine->model();
  const double source_rate = p.get_double("source-rate");
  std::unique_ptr<DepthSource> source;
  if (p.get("source") == "synthetic") {
    SyntheticSourceOptions so;
    so.rate_hz = source_rate;
    source = std::make_unique<SyntheticHandSource>(so);
  } else {
    PngDirectoryOptions po;
    po.directory = p.get("source");
    po.rate_hz = source_rate;
    po.loop = p.flag_set("loop");
    source = std::make_unique<PngDirectorySource>(po);
  }
  const bool json = p.flag_set("json");
  std::FILE* info = json ? stderr : stdout;
  std::fprintf(info, "hand pipeline: %s -> %s (%s, %s, %d thread(s)) at %.0f Hz\n", source->description().c_str(),
               p.get("model").c_str(), m.info.model_kind.c_str(), engine->precision_description().c_str(),
               engine->threads(), config.loop.rate_hz);
  JsonLinesSink json_sink(stdout);
  PrintSink print_sink(p.get_int("print-every"));
  SteadyClock clock;
  HandPredictor predictor{m.info.joint_names, m.info.lower_rad, m.info.upper_rad, m.image_size(),
                          [&](const float* in, float* out) { engine->run(in, out); }};
  HandPipelineIo io{source.get(), json ? static_cast<CommandSink*>(&json_sink) : &print_sink, &clock, stderr};
  HandPipeline pipeline(config, m.info.crop, predictor, io);
  // Ctrl-C ends the run after the tick in progress, with the report.
  std::atomic<bool> done{false};
  std::thread watcher([&] {
    while (!done.load()) {
      if (g_stop.load()) {
        pipeline.stop();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  const double seconds = p.get_double("seconds");
  try {
    pipeline.run(seconds > 0 ? seconds : std::numeric_limits<double>::infinity());
  } catch (...) {
    done = true;
    watcher.join();
    throw;
  }
  done = true;
  watcher.join();
  std::fprintf(info, "%s", pipeline.report().c_str());
  return 0;
}

}  // namespace transteleop
