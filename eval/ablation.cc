#include "eval/ablation.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string_view>
#include <thread>

#include "core/config_reader.h"
#include "core/error.h"
#include "dataset/dataset_config.h"
#include "dataset/generator.h"
#include "eval/evaluation_report.h"
#include "eval/report_doc.h"
#include "train/loop/trainer.h"

namespace transteleop {

namespace fs = std::filesystem;

namespace {


std::string existing_file(const std::string& base_dir, const std::string& path,
                          const std::string& where) {
  const std::string resolved = resolve_config_path(base_dir, path);
  if (!fs::is_regular_file(resolved))
    throw Error(str(where, ": '", path, "' (", resolved, ") does not exist"));
  return resolved;
}

// Merges `over` into `base`: maps key by key (recursively), anything else replaced.
YAML::Node merged(YAML::Node base, const YAML::Node& over) {
  if (!over.IsMap() || !base.IsMap()) return YAML::Clone(over);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    base[key] = base[key] ? merged(base[key], kv.second) : YAML::Clone(kv.second);
  }
  return base;
}

std::string map_yaml(ConfigReader& r, const std::string& key) {
  const YAML::Node n = r.get<YAML::Node>(key, YAML::Node());
  if (!n.IsDefined() || n.IsNull()) return "";
  if (!n.IsMap()) throw Error(str(r.where(), ": key '", key, "' expects a map"));
  return YAML::Dump(n);
}

}  // namespace

AblationConfig read_ablation_config(const std::string& path) {
  AblationConfig c;
  c.path = path;
  c.text = read_text_file(path, "ablation config");
  const std::string base = fs::path(path).parent_path().string();
  ConfigReader root = ConfigReader::parse(c.text, path);
  c.dataset = {"main", existing_file(base, root.require<std::string>("dataset"), root.where() + " dataset")};
  c.epochs = root.get_at_least("epochs", c.epochs, 1);
  c.seed = root.get<uint64_t>("seed", c.seed);
  c.threads = root.get_at_least("threads", c.threads, 0);
  c.common_overrides_yaml = map_yaml(root, "common_overrides");
  auto read_list = [&](const std::string& key, bool required) {
    const YAML::Node list = root.get<YAML::Node>(key, YAML::Node());
    if (!list.IsDefined() || list.IsNull()) {
      if (required) throw Error(str(path, ": missing required key '", key, "' (a list)"));
      return std::vector<ConfigReader>{};
    }
    if (!list.IsSequence()) throw Error(str(path, ": key '", key, "' expects a list"));
    std::vector<ConfigReader> out;
    for (size_t i = 0; i < list.size(); ++i)
      out.push_back(ConfigReader::parse(YAML::Dump(list[i]), path + " " + key + "[" + std::to_string(i) + "]"));
    return out;
  };
  auto check_name = [&](ConfigReader& r) {
    const std::string name = r.require<std::string>("name");
    const bool valid = !name.empty() && std::all_of(name.begin(), name.end(), [](char ch) {
      return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_';
    });
    if (!valid)
      throw Error(str(r.origin(), ": name '", name, "' must be lower-case letters, digits and _"));
    return name;
  };
  for (ConfigReader& r : read_list("runs", true)) {
    AblationRun run;
    run.name = check_name(r);
    run.config_path = existing_file(base, r.require<std::string>("config"), r.origin() + " config");
    run.overrides_yaml = map_yaml(r, "overrides");
    r.finish();
    for (const AblationRun& other : c.runs)
      if (other.name == run.name) throw Error(str(path, ": two runs are named '", run.name, "'"));
    c.runs.push_back(std::move(run));
  }
  for (ConfigReader& r : read_list("generalisation", false)) {
    AblationDataset d;
    d.name = check_name(r);
    if (d.name == "main") throw Error(str(r.origin(), ": the name 'main' is the main dataset's"));
    d.config_path = existing_file(base, r.require<std::string>("dataset"), r.origin() + " dataset");
    r.finish();
    c.generalisation.push_back(std::move(d));
  }
  if (root.has("evaluate")) {
    ConfigReader e = root.section("evaluate");
    c.split = e.get<std::string>("split", c.split);
    c.gallery = e.get_in_range("gallery", c.gallery, 0, 16);
    e.finish();
  }
  root.finish();
  for (const AblationRun& run : c.runs) (void)compose_run_config(c, run);  // checks the merge
  return c;
}

std::string compose_run_config(const AblationConfig& c, const AblationRun& run) {
  YAML::Node cfg;
  try {
    cfg = YAML::Load(read_text_file(run.config_path, "train config"));
    if (!c.common_overrides_yaml.empty()) cfg = merged(cfg, YAML::Load(c.common_overrides_yaml));
    YAML::Node over = run.overrides_yaml.empty() ? YAML::Node() : YAML::Load(run.overrides_yaml);
    if (over.IsMap()) cfg = merged(cfg, over);
    const bool own_seed = over.IsMap() && over["train"] && over["train"]["seed"];
    cfg["train"]["epochs"] = c.epochs;
    if (!own_seed) cfg["train"]["seed"] = c.seed;
    cfg["train"]["threads"] = c.threads;
    cfg["train"]["max_steps"] = 0;
    cfg["train"]["max_minutes"] = 0;
  } catch (const YAML::Exception& e) {
    throw Error(str(c.path, ": run '", run.name, "': ", e.what()));
  }
  YAML::Emitter out;
  out << cfg;
  return str("# ", run.name, ": ", run.config_path, " with the ablation's overrides (", c.path,
             ")\n", out.c_str(), "\n");
}

namespace {

const RunEvaluation* find_run(const std::vector<RunEvaluation>& runs, const std::string& name) {
  for (const RunEvaluation& r : runs)
    if (r.label == name) return &r;
  return nullptr;
}

std::string fmt(double v, int decimals = 4) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string interval(const Metric& m, int decimals = 4) { return format_metric(m, decimals); }

// "better", "worse" or "no significant difference" for a paired difference a - b of a metric
// where higher is better (or lower, with higher_better false).
std::string direction(const Metric& d, bool higher_better) {
  if (d.lo > 0) return higher_better ? "better" : "worse";
  if (d.hi < 0) return higher_better ? "worse" : "better";
  return "no significant difference";
}

// The worst of the paper's 17 joints of a run, by mean absolute error.
int worst_joint(const RunMetrics& m) {
  int worst = -1;
  for (int j : paper_joint_indices())
    if (worst < 0 || m.joint_mae_rad[size_t(j)].value > m.joint_mae_rad[size_t(worst)].value) worst = j;
  return worst;
}

}  // namespace

std::vector<ClaimResult> judge_claims(const std::vector<RunEvaluation>& runs,
                                      const MetricsOptions& mo) {
  std::vector<ClaimResult> out;
  const RunEvaluation* tt = find_run(runs, "transteleop");
  const RunEvaluation* nostn = find_run(runs, "nostn");
  const RunEvaluation* gan = find_run(runs, "ganteleop");
  const RunEvaluation* teach = find_run(runs, "teachnet");
  const RunEvaluation* robot = find_run(runs, "robotonly");
  const RunEvaluation* seed2 = find_run(runs, "transteleop_seed2");
  auto missing = [&](const std::string& claim, const std::string& needs) {
    out.push_back({claim, "not measured", "needs the runs " + needs});
  };
  const std::string mae = "mean_abs_joint_error_17_rad";

  {  // 1. every method below 0.05 rad
    const std::string claim = "Every method's mean joint error is below 0.05 rad.";
    std::string evidence;
    int below = 0, above = 0, unclear = 0;
    for (const RunEvaluation& r : runs) {
      const Metric* m = r.metrics.find(mae);
      if (!m) continue;
      evidence += r.label + " " + interval(*m) + "; ";
      if (m->hi < 0.05) ++below;
      else if (m->lo > 0.05) ++above;
      else ++unclear;
    }
    const std::string verdict = above == 0 && unclear == 0 ? "held"
                                : above > 0                ? "not held"
                                                           : "not measurable at this scale";
    out.push_back({claim, verdict, str(evidence, below, " below, ", above, " above, ", unclear,
                                       " not separable from 0.05 rad (17 joints, rad)")});
  }
  {  // 2. Robotonly best
    const std::string claim = "Robotonly (the robot image as input) does best.";
    if (!robot) {
      missing(claim, "robotonly");
    } else {
      std::string evidence;
      int better = 0, worse = 0, same = 0;
      for (const RunEvaluation& r : runs) {
        if (&r == robot) continue;
        const Metric d = paired_difference(robot->errors, r.errors, mae, mo);
        const std::string dir = direction(d, false);
        evidence += "robotonly - " + r.label + " " + interval(d) + " rad (" + dir + "); ";
        if (dir == "better") ++better;
        else if (dir == "worse") ++worse;
        else ++same;
      }
      out.push_back({claim, worse == 0 && same == 0 ? "held" : worse > 0 ? "not held" : "not measurable at this scale",
                     evidence + "mean joint error, 17 joints, paired over frames"});
    }
  }
  {  // 3. Transteleop about equal to GANteleop
    const std::string claim = "Transteleop and GANteleop are about equal in max-angle accuracy.";
    if (!tt || !gan) {
      missing(claim, "transteleop, ganteleop");
    } else {
      const Metric a = paired_difference(tt->errors, gan->errors, "auc_max_joint_17", mo);
      const Metric f = paired_difference(tt->errors, gan->errors, "frac_max_joint_17_below_0_2_rad", mo);
      const bool equal = direction(a, true) == "no significant difference" &&
                         direction(f, true) == "no significant difference";
      out.push_back({claim, equal ? "held" : "not held",
                     str("transteleop - ganteleop: AUC (a) ", interval(a, 3), " (",
                         direction(a, true), "), fraction at 0.2 rad ", interval(f, 3), " (",
                         direction(f, true), ")")});
    }
  }
  {  // 4. Transteleop about 10.6% better than TeachNet
    const std::string claim =
        "Transteleop is about 10.6% better than TeachNet in max-angle accuracy (AUC of (a) and "
        "the fraction at 0.2 rad).";
    if (!tt || !teach) {
      missing(claim, "transteleop, teachnet");
    } else {
      std::string evidence;
      bool better = true, worse = false;
      for (const char* name : {"auc_max_joint_17", "frac_max_joint_17_below_0_2_rad"}) {
        const Metric d = paired_difference(tt->errors, teach->errors, name, mo);
        const double base = teach->metrics.find(name)->value;
        const std::string dir = direction(d, true);
        better = better && dir == "better";
        worse = worse || dir == "worse";
        evidence += str(name, ": transteleop - teachnet ", interval(d, 3),
                        base > 0 ? str(" = ", fmt(100 * d.value / base, 1), "% of TeachNet's ",
                                       fmt(base, 3))
                                 : std::string(" (TeachNet's is 0)"),
                        " (", dir, "); ");
      }
      out.push_back({claim, better ? "held (the direction; the size is in the evidence)"
                            : worse ? "not held"
                                    : "not measurable at this scale",
                     evidence});
    }
  }
  {  // 5. STN no significant gain
    const std::string claim = "The spatial transformer brings no significant gain.";
    if (!tt || !nostn) {
      missing(claim, "transteleop, nostn");
    } else {
      const Metric d = paired_difference(tt->errors, nostn->errors, mae, mo);
      std::string evidence = str("transteleop - nostn, mean joint error: ", interval(d), " rad (",
                                 direction(d, false), ", over test frames, one training seed)");
      std::string verdict = direction(d, false) == "no significant difference" ? "held" : "not held";
      if (seed2) {
        const Metric s = paired_difference(tt->errors, seed2->errors, mae, mo);
        evidence += str("; seed 1 - seed 2 of Transteleop: ", interval(s),
                        " rad: a difference of ", fmt(std::abs(s.value)),
                        " rad between two training seeds of one model");
        if (std::abs(d.value) <= std::abs(s.value)) verdict = "held (within the seed-to-seed difference)";
      } else {
        evidence += "; the frames' interval does not include training-seed variance (one seed)";
        verdict += " (one seed only)";
      }
      out.push_back({claim, verdict, evidence});
    }
  }
  {  // 6. THJ5 worst joint
    const std::string claim = "The largest error is on THJ5.";
    if (runs.empty()) {
      missing(claim, "any");
    } else {
      std::string evidence;
      int thj5 = 0;
      for (const RunEvaluation& r : runs) {
        const int w = worst_joint(r.metrics);
        const std::string name = r.metrics.joint_names[size_t(w)];
        evidence += r.label + ": " + name + " " + fmt(r.metrics.joint_mae_rad[size_t(w)].value) + " rad; ";
        if (name == "THJ5") ++thj5;
      }
      out.push_back({claim, thj5 == int(runs.size()) ? "held" : thj5 > 0 ? "held for some runs" : "not held",
                     evidence + "worst of the 17 joints, mean absolute error"});
    }
  }
  return out;
}

namespace {

// `text` without its leading comment lines: a composed train config's first line names the files
// by the paths the command was given, which depend on the working directory.
std::string_view without_leading_comments(std::string_view text) {
  while (!text.empty() && text.front() == '#') {
    const size_t eol = text.find('\n');
    text.remove_prefix(eol == std::string_view::npos ? text.size() : eol + 1);
  }
  return text;
}

// Writes `text` to `path`, or checks that the file already there holds it (a rerun of the same
// ablation, from any working directory); Error naming the file when it differs.
void write_or_check(const std::string& path, const std::string& text, const std::string& what) {
  if (fs::exists(path)) {
    if (without_leading_comments(read_text_file(path, "file")) != without_leading_comments(text))
      throw Error(str("'", path, "' holds another ", what,
                      " than this ablation config makes: this output directory was made by "
                      "another config (or an edited one); choose another --out"));
    return;
  }
  write_text_atomically(path, text);
}

// The radians-against-normalised finding: both compact Transteleops, overall and on the joints
// the normalised loss weights least (the widest ranges).
void add_radians_section(const std::vector<RunEvaluation>& runs, const MetricsOptions& mo,
                         ReportDoc* doc) {
  const RunEvaluation* norm = find_run(runs, "transteleop");
  const RunEvaluation* rad = find_run(runs, "transteleop_radians");
  if (!norm || !rad) return;
  doc->heading("Our finding: the joint loss in radians against normalised units", 2);
  doc->paragraph(
      "The release trains the joint output on angles normalised to each joint's range, so the "
      "MSE weights a joint by 1/range^2 and the joints with the widest ranges count least. "
      "transteleop_radians is the same model, data and seed with the loss on radians "
      "(joint_output: radians). Differences are radians minus normalised, paired over frames.");
  std::vector<std::vector<std::string>> rows = {{"metric", "normalised", "radians", "radians - normalised"}};
  for (const char* name : {"mean_abs_joint_error_17_rad", "mean_abs_joint_error_22_rad",
                           "auc_max_joint_17", "frac_max_joint_17_below_0_2_rad",
                           "mean_keypoint_error_mm"}) {
    const Metric d = paired_difference(rad->errors, norm->errors, name, mo);
    rows.push_back({name, interval(*norm->metrics.find(name)), interval(*rad->metrics.find(name)),
                    interval(d)});
  }
  doc->table(std::move(rows));
  // The per-joint comparison, worst joints of the normalised run first.
  std::vector<int> order = paper_joint_indices();
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return norm->metrics.joint_mae_rad[size_t(a)].value > norm->metrics.joint_mae_rad[size_t(b)].value;
  });
  std::vector<std::vector<std::string>> joints = {{"joint (worst first)", "normalised (rad)", "radians (rad)", "radians - normalised"}};
  for (int j : order) {
    const std::string name = "mae_rad_" + norm->metrics.joint_names[size_t(j)];
    joints.push_back({norm->metrics.joint_names[size_t(j)], interval(norm->metrics.joint_mae_rad[size_t(j)]),
                      interval(rad->metrics.joint_mae_rad[size_t(j)]),
                      interval(paired_difference(rad->errors, norm->errors, name, mo))});
  }
  doc->table(std::move(joints));
}

void add_generalisation_section(const std::vector<RunEvaluation>& main,
                                const std::vector<std::vector<RunEvaluation>>& sets,
                                const std::vector<AblationDataset>& names, ReportDoc* doc) {
  if (sets.empty()) return;
  doc->heading("Generalisation: test sets of another distribution", 2);
  doc->paragraph(
      "The same checkpoints on test shards generated with another seed and a shifted "
      "distribution (the dataset configs named below). 'kept' is the shifted AUC of curve (a) "
      "over the main test set's: how much of the max-angle accuracy survives the shift.");
  std::vector<std::vector<std::string>> rows = {{"run", "set", "mean abs joint error, 17 (rad)", "AUC (a), 17", "kept", "mean keypoint error (mm)"}};
  for (size_t s = 0; s < sets.size(); ++s)
    for (size_t i = 0; i < main.size(); ++i) {
      const RunMetrics& m0 = main[i].metrics;
      const RunMetrics& m = sets[s][i].metrics;
      const double a0 = m0.find("auc_max_joint_17")->value, a = m.find("auc_max_joint_17")->value;
      if (s == 0)
        rows.push_back({main[i].label, "main test", interval(*m0.find("mean_abs_joint_error_17_rad")),
                        interval(*m0.find("auc_max_joint_17"), 3), "1", interval(*m0.find("mean_keypoint_error_mm"), 2)});
      rows.push_back({main[i].label, names[s].name, interval(*m.find("mean_abs_joint_error_17_rad")),
                      interval(*m.find("auc_max_joint_17"), 3), a0 > 0 ? fmt(a / a0, 2) : "-",
                      interval(*m.find("mean_keypoint_error_mm"), 2)});
    }
  std::stable_sort(rows.begin() + 1, rows.end(), [](const auto& a, const auto& b) { return a[0] < b[0]; });
  doc->table(std::move(rows));
  for (size_t s = 0; s < names.size(); ++s)
    doc->paragraph(str("Set ", names[s].name, ": `", names[s].config_path, "`."));
}

}  // namespace

AblateResult run_ablation(const AblateOptions& o) {
  AblationConfig c = read_ablation_config(o.config_path);
  if (o.threads >= 0) c.threads = o.threads;
  const std::string out = o.out_dir;
  fs::create_directories(out + "/configs");
  write_or_check(out + "/ablation.yaml", c.text, "ablation config");
  auto say = [&](const std::string& s) {
    if (o.log) std::fprintf(o.log, "ablate: %s\n", s.c_str());
  };

  // 1. The datasets (complete shards are skipped).
  std::vector<AblationDataset> datasets = {c.dataset};
  datasets.insert(datasets.end(), c.generalisation.begin(), c.generalisation.end());
  for (const AblationDataset& d : datasets) {
    const DatasetConfig dc = load_dataset_config(d.config_path);
    RunOptions ro;
    ro.shards = {0, dc.num_shards};
    ro.threads = c.threads > 0 ? c.threads : std::max(1, int(std::thread::hardware_concurrency()));
    ro.log = o.log;
    ro.label = "data " + d.name;
    say(str("dataset ", d.name, " (", d.config_path, ") into ", out, "/data/", d.name));
    generate_dataset(dc, out + "/data/" + d.name, ro);
  }
  const std::string data = out + "/data/main";

  // 2. The runs: skipped when done, resumed when started.
  for (const AblationRun& run : c.runs) {
    const std::string cfg_path = out + "/configs/" + run.name + ".yaml";
    write_or_check(cfg_path, compose_run_config(c, run), "train config");
    const std::string dir = out + "/runs/" + run.name;
    if (fs::exists(dir + "/DONE")) {
      say("run " + run.name + ": done, skipped");
      continue;
    }
    TrainRunOptions t;
    t.config_path = cfg_path;
    t.data_dir = data;
    t.run_dir = dir;
    t.resume = fs::exists(dir + "/last.ckpt");
    if (!t.resume && fs::exists(dir)) fs::remove_all(dir);  // killed before its first checkpoint
    t.stop = o.stop;
    t.out = o.log;
    say(str("run ", run.name, t.resume ? ": resuming from last.ckpt" : ": training"));
    const TrainRunResult r = run_training(t);
    if (!r.finished) {
      say(str("run ", run.name, " stopped at step ", r.global_step,
              "; rerun the same command to resume"));
      return {false, ""};
    }
    write_text_atomically(dir + "/DONE", str("finished at step ", r.global_step, "\n"));
  }

  // 3. Evaluation: every run on the main test split, then on each generalisation set.
  const std::string report = out + "/report";
  MetricsOptions mo;
  auto evaluate_all = [&](const std::string& data_dir, int gallery) {
    std::vector<RunEvaluation> runs;
    for (const AblationRun& run : c.runs) {
      RunEvaluationOptions e;
      e.run = out + "/runs/" + run.name;
      e.label = run.name;
      e.data_dir = data_dir;
      e.split = c.split;
      e.cache_dir = report + "/cache";
      e.threads = c.threads;
      e.gallery_frames = gallery;
      e.metrics = mo;
      e.log = o.log;
      runs.push_back(evaluate_run(e));
    }
    return runs;
  };
  const std::vector<RunEvaluation> main = evaluate_all(data, c.gallery);
  std::vector<std::vector<RunEvaluation>> shifted;
  for (const AblationDataset& d : c.generalisation)
    shifted.push_back(evaluate_all(out + "/data/" + d.name, 0));

  // 4. The report.
  ReportDoc doc("Ablation: " + fs::path(c.path).filename().string());
  doc.heading("What was run", 2);
  doc.pre(str("transteleop ablate --config ", c.path, " --out ", out, "\nrevision: ",
              build_source_revision()));
  doc.paragraph(str(c.runs.size(), " runs, each trained for ", c.epochs,
                    " epochs of the same training shards with seed ", c.seed,
                    " (unless its overrides say otherwise), scored on the ", c.split,
                    " split; the composed train configs are in configs/."));
  doc.heading("The paper's claims", 2);
  std::vector<std::vector<std::string>> claims = {{"claim", "verdict", "evidence (95% intervals)"}};
  for (const ClaimResult& cr : judge_claims(main, mo)) claims.push_back({cr.claim, cr.verdict, cr.evidence});
  doc.table(std::move(claims));
  EvaluationReportOptions ro;
  ro.out_dir = report;
  ro.heading = "Results on the main test split";
  ro.metrics = mo;
  add_evaluation_section(main, ro, &doc);
  add_radians_section(main, mo, &doc);
  add_generalisation_section(main, shifted, c.generalisation, &doc);
  doc.heading("Configuration", 2);
  doc.pre(c.text);

  std::vector<RunMetrics> rows;
  for (const RunEvaluation& r : main) rows.push_back(r.metrics);
  for (size_t s = 0; s < shifted.size(); ++s)
    for (const RunEvaluation& r : shifted[s]) {
      rows.push_back(r.metrics);
      rows.back().run = r.label + "@" + c.generalisation[s].name;
    }
  write_metrics_csv(report + "/metrics.csv", metric_rows(rows));
  write_report_doc(report, doc);
  if (o.log) std::fprintf(o.log, "%s", format_text_table(summary_table(main)).c_str());
  say("report: " + report + "/report.html (and report.md, metrics.csv)");
  return {true, report};
}

}  // namespace transteleop
