// transteleop <subcommand> [options]: the one CLI of the toolkit.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "core/error.h"
#include "core/text_match.h"

namespace {

struct Subcommand {
  const char* name;
  const char* summary;
  int (*run)(int, char**);
};

const Subcommand kSubcommands[] = {
#ifndef TT_RUNTIME_ONLY
    {"dataset", "make, import and inspect paired human/robot HDF5 shards (generate, inspect, import-bighand)",
     transteleop::run_dataset_command},
    {"evaluate", "score trained runs on a dataset split and write the comparison report",
     transteleop::run_evaluate_command},
    {"ablate", "train, score and compare the paper's methods as one resumable job",
     transteleop::run_ablate_command},
    {"export", "export a trained generator as a frozen model file for the runtime (and as ONNX)",
     transteleop::run_export_command},
#endif
    {"hand", "run the hand teleop pipeline (depth frames -> network -> hand commands at 10 Hz)",
     transteleop::run_hand_command},
    {"infer", "joint angles for depth PNG frames on an exported model, with the latency",
     transteleop::run_infer_command},
#ifndef TT_RUNTIME_ONLY
    {"model", "inspect a robot model: 'model info MODEL' prints joints, limits and link poses",
     transteleop::run_model_command},
    {"render", "render a robot or human hand at given joints to depth PNGs (full frame and crop)",
     transteleop::run_render_command},
    {"train", "train Transteleop or a baseline on dataset shards (checkpoints, exact --resume, MPI)",
     transteleop::run_train_command},
#endif
};

void print_usage(FILE* out) {
  std::fprintf(out,
               "Usage: transteleop <subcommand> [options]\n\n"
               "Vision-and-IMU teleoperation of a robot hand and arm (Transteleop).\n\n"
               "Subcommands:\n");
  for (const Subcommand& s : kSubcommands) std::fprintf(out, "  %-8s %s\n", s.name, s.summary);
  std::fprintf(out, "\nRun 'transteleop <subcommand> --help' for its options.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
    print_usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  for (const Subcommand& s : kSubcommands) {
    if (name != s.name) continue;
    try {
      return s.run(argc - 2, argv + 2);
    } catch (const transteleop::Error& e) {
      std::fprintf(stderr, "transteleop %s: error: %s\n", s.name, e.what());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "transteleop %s: internal error: %s\n", s.name, e.what());
      return 1;
    }
  }
  std::vector<std::string> names;
  for (const Subcommand& s : kSubcommands) names.push_back(s.name);
  std::fprintf(stderr, "transteleop: unknown subcommand '%s'%s\n\n", name.c_str(),
               transteleop::did_you_mean(name, names).c_str());
  print_usage(stderr);
  return 2;
}
