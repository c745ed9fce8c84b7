// transteleop dataset generate | inspect | import-bighand: the paired-data factory's commands.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "core/text_match.h"
#include "dataset/bighand_import.h"
#include "dataset/dataset_config.h"
#include "dataset/dataset_inspect.h"
#include "dataset/generator.h"
#include "render/depth_png.h"

namespace transteleop {
namespace {

int default_threads() { return int(std::max(1u, std::thread::hardware_concurrency())); }

int threads_option(const ArgParser& p) {
  const int threads = p.get_int("threads");
  if (threads < 1) throw Error(str("--threads expects a count >= 1, found ", threads));
  return threads;
}

void print_run_report(const RunReport& r, const char* what) {
  const int64_t drawn = r.pairs_written + r.rejected.total();
  std::printf("%s: %lld shard(s) written, %lld already complete; %lld pairs in %.1f s (%.0f pairs/s)\n",
              what, static_cast<long long>(r.shards_written), static_cast<long long>(r.shards_skipped),
              static_cast<long long>(r.pairs_written), r.seconds,
              r.seconds > 0 ? double(r.pairs_written) / r.seconds : 0.0);
  std::printf("rejected candidates: %lld of %lld (fingertip error %lld, human crop %lld, robot crop %lld)\n",
              static_cast<long long>(r.rejected.total()), static_cast<long long>(drawn),
              static_cast<long long>(r.rejected.retarget), static_cast<long long>(r.rejected.human_crop),
              static_cast<long long>(r.rejected.robot_crop));
  const double busy = r.stages.total();
  if (busy > 0) {
    std::printf("worker time per stage (summed over threads; per written pair):\n");
    for (const auto& [stage, s] : r.stages.seconds)
      std::printf("  %-13s %8.2f s  %6.1f%%  %7.3f ms\n", stage.c_str(), s, 100.0 * s / busy,
                  r.pairs_written > 0 ? 1e3 * s / double(r.pairs_written) : 0.0);
    std::printf("  %-13s %8.2f s  (writer thread: compression, checksums, I/O)\n", "write",
                r.write_seconds);
  }
}

int run_generate(int argc, char** argv) {
  ArgParser p("transteleop dataset generate",
              "Generate paired human/robot shards from a dataset config (docs/dataset.md).\n"
              "Shard k is a pure function of (config, k): the same bytes for any --threads and on\n"
              "any machine, so a cluster can split the work with --shards. A rerun skips complete\n"
              "shards and redoes unfinished ones.");
  p.option("config", "YAML", "dataset config, e.g. configs/dataset/demo.yaml");
  p.option("out", "DIR", "output directory (shards go to DIR/<split>/shard-NNNNN.h5)");
  p.option("shards", "A:B", "only shards A..B-1 (also A:, :B, or K); default all");
  p.option("threads", "N", "worker threads (one renderer each)", std::to_string(default_threads()));
  p.flag("quiet", "no progress bar");
  p.epilog("Example:\n  transteleop dataset generate --config configs/dataset/demo.yaml --out out/dataset/demo\n"
           "  transteleop dataset generate --config configs/dataset/paper.yaml --out D --shards 100:200 --threads 2");
  if (!p.parse(argc, argv)) return p.exit_code();
  if (!p.has("config")) throw Error("generate needs --config YAML (e.g. configs/dataset/demo.yaml)");
  if (!p.has("out")) throw Error("generate needs --out DIR");
  const DatasetConfig config = load_dataset_config(p.get("config"));
  RunOptions options;
  options.shards = p.has("shards") ? parse_shard_range(p.get("shards"), config.num_shards)
                                   : ShardRange{0, config.num_shards};
  options.threads = threads_option(p);
  options.progress = p.flag_set("quiet") ? ProgressStyle::kSilent : ProgressStyle::kAuto;
  std::fprintf(stderr, "generate: shards %lld..%lld of %lld (%lld pairs each) into %s, %d thread(s)\n",
               static_cast<long long>(options.shards.begin), static_cast<long long>(options.shards.end - 1),
               static_cast<long long>(config.num_shards), static_cast<long long>(config.samples_per_shard),
               p.get("out").c_str(), options.threads);
  const RunReport report = generate_dataset(config, p.get("out"), options);
  print_run_report(report, "generate");
  return 0;
}

int run_inspect(int argc, char** argv) {
  ArgParser p("transteleop dataset inspect",
              "Read every shard under DIR, verify every sample's checksums (HDF5 Fletcher32 and the\n"
              "per-sample CRC-32), and print counts per split, rejected-candidate counts,\n"
              "retargeting residuals and joint histograms. Exits 1 when anything is damaged.");
  p.positional("DIR", "dataset directory (the --out of generate or import-bighand)");
  p.option("sheet", "PNG", "also write a contact sheet: human crop | robot crop | keypoints + alpha");
  p.option("samples", "N", "pairs on the contact sheet, spread over the dataset", "8");
  p.flag("quiet", "no progress bar");
  if (!p.parse(argc, argv)) return p.exit_code();
  const DatasetSummary summary =
      inspect_dataset(p.positional_value("DIR"), stderr,
                      p.flag_set("quiet") ? ProgressStyle::kSilent : ProgressStyle::kAuto);
  std::fputs(format_dataset_summary(summary).c_str(), stdout);
  if (p.has("sheet")) {
    const int samples = p.get_int("samples");
    if (samples < 1) throw Error(str("--samples expects a count >= 1, found ", samples));
    std::vector<Pair> pairs;
    std::vector<std::string> captions;
    pick_pairs(summary, samples, &pairs, &captions);
    const std::string sheet = p.get("sheet");
    const std::filesystem::path parent = std::filesystem::path(sheet).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    write_png(sheet, pair_contact_sheet(pairs, captions));
    std::printf("contact sheet: %s (%zu pairs)\n", sheet.c_str(), pairs.size());
  }
  return summary.problem_count == 0 ? 0 : 1;
}

int run_import_bighand(int argc, char** argv) {
  ArgParser p("transteleop dataset import-bighand",
              "Pair real depth recordings laid out like BigHand2.2M (a label file: frame name and\n"
              "21 keypoints x 3 in mm per line; 16-bit depth PNGs) with rendered robot images:\n"
              "crop the human depth, retarget the keypoints, render and crop the robot, write shards.");
  p.option("labels", "FILE", "label file (e.g. Training_Annotation.txt)");
  p.option("depth-dir", "DIR", "directory of the 16-bit depth PNGs named in the label file");
  p.option("config", "YAML", "import config (frames_per_shard, split, camera, robot, crops; "
           "see dataset/bighand_import.h and docs/dataset.md)");
  p.option("out", "DIR", "output directory");
  p.option("shards", "A:B", "only shards A..B-1; default all");
  p.option("threads", "N", "worker threads", std::to_string(default_threads()));
  p.flag("quiet", "no progress bar");
  if (!p.parse(argc, argv)) return p.exit_code();
  for (const char* required : {"labels", "depth-dir", "config", "out"})
    if (!p.has(required)) throw Error(str("import-bighand needs --", required));
  const BigHandImportConfig config = load_bighand_import_config(p.get("config"));
  const BigHandImportPlan plan = plan_bighand_import(config, p.get("labels"));
  RunOptions options;
  options.shards = p.has("shards") ? parse_shard_range(p.get("shards"), plan.num_shards)
                                   : ShardRange{0, plan.num_shards};
  options.threads = threads_option(p);
  options.progress = p.flag_set("quiet") ? ProgressStyle::kSilent : ProgressStyle::kAuto;
  const RunReport report =
      import_bighand(config, p.get("labels"), p.get("depth-dir"), p.get("out"), options);
  print_run_report(report, "import-bighand");
  return 0;
}

struct DatasetSubcommand {
  const char* name;
  const char* summary;
  int (*run)(int, char**);
};
const DatasetSubcommand kDatasetSubcommands[] = {
    {"generate", "make shards from a dataset config (--shards A:B for a cluster node)", run_generate},
    {"import-bighand", "pair BigHand-layout recordings with rendered robot images", run_import_bighand},
    {"inspect", "verify every sample, print counts and histograms, write a contact sheet", run_inspect},
};

void print_dataset_usage(FILE* out) {
  std::fprintf(out, "Usage: transteleop dataset <generate|inspect|import-bighand> [options]\n\n"
                    "The paired human/robot dataset factory (HDF5 shards; schema in docs/dataset.md).\n\n");
  for (const DatasetSubcommand& s : kDatasetSubcommands)
    std::fprintf(out, "  %-15s %s\n", s.name, s.summary);
  std::fprintf(out, "\nRun 'transteleop dataset <subcommand> --help' for its options.\n");
}

}  // namespace

int run_dataset_command(int argc, char** argv) {
  if (argc < 1 || !std::strcmp(argv[0], "--help") || !std::strcmp(argv[0], "-h")) {
    print_dataset_usage(argc < 1 ? stderr : stdout);
    return argc < 1 ? 2 : 0;
  }
  const std::string name = argv[0];
  for (const DatasetSubcommand& s : kDatasetSubcommands)
    if (name == s.name) return s.run(argc - 1, argv + 1);
  std::vector<std::string> names;
  for (const DatasetSubcommand& s : kDatasetSubcommands) names.push_back(s.name);
  std::fprintf(stderr, "transteleop dataset: unknown subcommand '%s'%s\n\n", name.c_str(),
               did_you_mean(name, names).c_str());
  print_dataset_usage(stderr);
  return 2;
}

}  // namespace transteleop
