// `transteleop ablate --config configs/ablation/demo.yaml --out DIR`: the paper's comparison as
// one resumable job. It generates the datasets the config names (OUT/data/<name>/, skipping
// complete shards), trains every run on the same shards for the same number of epochs with the
// same seed (OUT/runs/<name>/; a finished run is skipped, an unfinished one resumed from its
// last.ckpt), scores them all on the same test split and on each generalisation set, and writes
// OUT/report/ (eval/evaluation_report.h) with the paper's claims judged from the numbers.
//
// Config (every key in docs/evaluation.md):
//   dataset: ../dataset/demo_20k.yaml     # relative to the config file
//   epochs: 2                             # every run: the same training images
//   seed: 1                               # every run's train.seed unless its overrides set one
//   threads: 0                            # per run; 0 = every core
//   common_overrides: {optimizer: {step_epochs: 1}}   # merged into every run's train config
//   runs:                                 # name: [a-z0-9_]+ ; the claims use the names below
//     - {name: transteleop, config: ../train/transteleop_compact.yaml}
//     - {name: nostn, config: ..., overrides: {...}}
//   generalisation:                       # optional: test sets of another distribution
//     - {name: shifted, dataset: ../dataset/shifted_test.yaml}
//   evaluate: {split: test, gallery: 4}
// The claims read the runs named transteleop, nostn, ganteleop, teachnet, robotonly and, when
// present, transteleop_seed2 (a second training seed) and transteleop_radians (the joint loss in
// radians); a claim whose runs are missing is reported as not measured.
#pragma once

#include <atomic>
#include <cstdio>
#include <string>
#include <vector>

#include "eval/run_evaluation.h"

namespace transteleop {

struct AblationRun {
  std::string name;
  std::string config_path;     // resolved
  std::string overrides_yaml;  // "" or a YAML map merged into the config
};

struct AblationDataset {
  std::string name;
  std::string config_path;  // resolved dataset config
};

struct AblationConfig {
  std::string path, text;
  AblationDataset dataset;  // name "main"
  int epochs = 2;
  uint64_t seed = 1;
  int threads = 0;
  std::string common_overrides_yaml;
  std::vector<AblationRun> runs;
  std::vector<AblationDataset> generalisation;
  std::string split = "test";
  int gallery = 4;
};

// Error naming the file and key for an unknown key (closest valid one), a missing required key,
// a bad run name, two runs of one name, or a file that does not exist.
AblationConfig read_ablation_config(const std::string& path);

// The train config of one run: its config file with common_overrides and then its overrides
// merged in (maps key by key, anything else replaced), then train.epochs, train.seed (unless the
// run's overrides set it), train.threads, train.max_steps 0 and train.max_minutes 0 set.
std::string compose_run_config(const AblationConfig& config, const AblationRun& run);

struct AblateOptions {
  std::string config_path, out_dir;
  int threads = -1;    // overrides the config's when >= 0
  FILE* log = stderr;
  const std::atomic<bool>* stop = nullptr;  // Ctrl-C: stop after the current step
};

struct AblateResult {
  bool finished = false;  // every run trained and the report written
  std::string report_dir;
};

AblateResult run_ablation(const AblateOptions& options);

// One paper claim, judged.
struct ClaimResult {
  std::string claim;    // the paper's claim, in our words
  std::string verdict;  // "held", "not held", "not measurable at this scale", "not measured"
  std::string evidence; // the numbers and intervals it rests on
};

// The paper's claims (docs/paper_facts.md §5) judged on the runs scored on the same frames.
std::vector<ClaimResult> judge_claims(const std::vector<RunEvaluation>& runs,
                                      const MetricsOptions& metrics = {});

}  // namespace transteleop
