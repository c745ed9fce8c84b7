#include "eval/ablation.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "tests/core/error_text.h"
#include "tests/core/shipped_configs.h"
#include "tests/core/temp_dir.h"
#include "tests/eval/eval_test_support.h"
#include "train/loop/train_config.h"
#include "train/model/model.h"
#include "train/model/model_config.h"
#include "tests/dataset/test_pairs.h"

namespace transteleop {
namespace {

namespace fs = std::filesystem;
using testing::error_of;

std::string write(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
  return path;
}

const std::string kConfigs = std::string(TT_SOURCE_DIR) + "/configs";

// The shipped ablation configs read, and every run's composed train config parses with the
// ablation's epochs and seed in it; the demo's models build.
TEST(AblationConfigTest, ShippedConfigsComposeValidTrainConfigs) {
  const std::vector<std::string> shipped = testing::shipped_configs("ablation");
  EXPECT_EQ(shipped.size(), 2u);  // demo.yaml, paper.yaml
  for (const std::string& path : shipped) {
    const std::string name = fs::path(path).filename().string();
    SCOPED_TRACE(name);
    const AblationConfig c = read_ablation_config(path);
    ASSERT_GE(c.runs.size(), 5u);
    for (const char* needed : {"transteleop", "nostn", "ganteleop", "teachnet", "robotonly"})
      EXPECT_TRUE(std::any_of(c.runs.begin(), c.runs.end(),
                              [&](const AblationRun& r) { return r.name == needed; }))
          << needed;
    for (const AblationRun& run : c.runs) {
      const TrainConfig t = parse_train_config(compose_run_config(c, run), run.name);
      EXPECT_EQ(t.loop.epochs, c.epochs) << run.name;
      EXPECT_EQ(t.loop.seed, run.name == "transteleop_seed2" ? 2u : c.seed) << run.name;
      EXPECT_EQ(t.loop.max_steps, 0) << run.name;
      if (name == "demo.yaml") {
        EXPECT_NO_THROW(make_model(t.model)) << run.name;
      }
    }
    EXPECT_EQ(c.generalisation.size(), 2u);
  }
}

TEST(AblationConfigTest, OverridesMergeKeyByKey) {
  TempDir dir;
  const std::string base = write(dir.path().string() + "/base.yaml",
                                 "model: {kind: transteleop, variant: compact, stn: true}\n"
                                 "optimizer: {lr: 0.002, step_epochs: 30}\ntrain: {seed: 9}\n");
  write(dir.path().string() + "/data.yaml", "seed: 1\n");
  const std::string cfg = write(dir.path().string() + "/a.yaml",
                                "dataset: data.yaml\nepochs: 3\nseed: 4\n"
                                "common_overrides: {optimizer: {step_epochs: 1}}\n"
                                "runs:\n  - {name: a, config: base.yaml}\n"
                                "  - {name: b, config: base.yaml, overrides: {model: {stn: false}, train: {seed: 7}}}\n");
  const AblationConfig c = read_ablation_config(cfg);
  const YAML::Node a = YAML::Load(compose_run_config(c, c.runs[0]));
  const YAML::Node b = YAML::Load(compose_run_config(c, c.runs[1]));
  EXPECT_EQ(a["optimizer"]["lr"].as<double>(), 0.002);  // kept
  EXPECT_EQ(a["optimizer"]["step_epochs"].as<int>(), 1);  // common override
  EXPECT_EQ(a["train"]["seed"].as<int>(), 4);  // the ablation's seed over the file's
  EXPECT_EQ(a["train"]["epochs"].as<int>(), 3);
  EXPECT_TRUE(a["model"]["stn"].as<bool>());
  EXPECT_FALSE(b["model"]["stn"].as<bool>());
  EXPECT_EQ(b["model"]["variant"].as<std::string>(), "compact");
  EXPECT_EQ(b["train"]["seed"].as<int>(), 7);  // the run's own seed
  (void)base;
}

TEST(AblationConfigTest, BadConfigsNameTheProblem) {
  TempDir dir;
  write(dir.path().string() + "/base.yaml", "model: {kind: transteleop}\n");
  write(dir.path().string() + "/data.yaml", "seed: 1\n");
  auto err = [&](const std::string& text) {
    return error_of([&] { read_ablation_config(write(dir.path().string() + "/x.yaml", text)); });
  };
  EXPECT_NE(err("dataset: data.yaml\nepoch: 2\nruns: [{name: a, config: base.yaml}]\n").find("epochs"),
            std::string::npos);
  EXPECT_NE(err("dataset: data.yaml\nruns: [{name: a, config: base.yaml}, {name: a, config: base.yaml}]\n")
                .find("two runs are named 'a'"),
            std::string::npos);
  EXPECT_NE(err("dataset: data.yaml\nruns: [{name: A-1, config: base.yaml}]\n").find("name 'A-1'"),
            std::string::npos);
  EXPECT_NE(err("dataset: data.yaml\nruns: [{name: a, config: nothere.yaml}]\n").find("nothere.yaml"),
            std::string::npos);
  EXPECT_NE(err("dataset: data.yaml\n").find("runs"), std::string::npos);
  EXPECT_NE(err("runs: [{name: a, config: base.yaml}]\n").find("dataset"), std::string::npos);
}

// Hand-made runs whose verdicts are known by construction: Robotonly off by 0.01 rad on every
// joint, the others by 0.1 rad; Transteleop and GANteleop identical; TeachNet worse; the
// largest error on THJ5 for every run.
RunEvaluation made_run(const std::string& label, double offset, double thj5_extra) {
  SplitPredictions p = exact_predictions(200);
  const int thj5 = joint_index_of("THJ5");
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < kTestJoints; ++j) {
      // Alternating signs per frame keep the errors exact while the predictions move.
      const double e = offset * (1.0 + 0.2 * ((i % 5) / 4.0)) + (j == thj5 ? thj5_extra : 0.0);
      p.predicted[size_t(i * kTestJoints + j)] += float(i % 2 ? e : -e);
    }
  RunEvaluation r;
  r.label = label;
  r.errors = compute_frame_errors(p);
  r.metrics = summarize_metrics(r.errors);
  r.metrics.run = label;
  return r;
}

TEST(AblationClaimsTest, VerdictsFollowTheNumbers) {
  const std::vector<RunEvaluation> runs = {
      made_run("transteleop", 0.1, 0.05), made_run("nostn", 0.1, 0.05),
      made_run("ganteleop", 0.1, 0.05),   made_run("teachnet", 0.15, 0.05),
      made_run("robotonly", 0.01, 0.05)};
  const std::vector<ClaimResult> claims = judge_claims(runs);
  ASSERT_EQ(claims.size(), 6u);
  EXPECT_EQ(claims[0].verdict, "not held");  // 0.1 rad is above 0.05
  EXPECT_EQ(claims[1].verdict, "held");      // Robotonly best
  EXPECT_EQ(claims[2].verdict, "held");      // identical errors: no difference
  EXPECT_EQ(claims[3].verdict.rfind("held", 0), 0u) << claims[3].evidence;  // better than TeachNet
  EXPECT_EQ(claims[4].verdict, "held (one seed only)");  // nostn identical
  EXPECT_EQ(claims[5].verdict, "held");      // THJ5 worst everywhere
  EXPECT_NE(claims[5].evidence.find("THJ5"), std::string::npos);

  // Missing runs make a claim not measured; a reversed ordering makes it not held.
  const std::vector<RunEvaluation> two = {made_run("transteleop", 0.1, 0.0),
                                          made_run("teachnet", 0.01, 0.0)};
  const std::vector<ClaimResult> c2 = judge_claims(two);
  EXPECT_EQ(c2[1].verdict, "not measured");  // no robotonly
  EXPECT_EQ(c2[3].verdict, "not held");       // TeachNet better here
  EXPECT_EQ(c2[4].verdict, "not measured");   // no nostn
}

// The whole job on a tiny real dataset: data, three tiny runs, report; then a rerun skips the
// runs and reads the cache; a stopped run resumes.
TEST(AblationRunTest, RunsResumesAndReports) {
  TempDir dir;
  const std::string d = dir.path().string();
  write(d + "/data.yaml", str("seed: 3\nnum_shards: 3\nsamples_per_shard: 8\n"
                              "split: {fractions: {train: 0.34, val: 0.33, test: 0.33}}\n"
                              "robot: {mapping: ", kConfigs, "/robots/shadow_e_right.yaml}\n"));
  write(d + "/shifted.yaml", str("seed: 4\nnum_shards: 1\nsamples_per_shard: 8\n"
                                 "split: {fractions: {train: 0, val: 0, test: 1}}\n"
                                 "robot: {mapping: ", kConfigs, "/robots/shadow_e_right.yaml}\n"
                                 "pose_sampler: {scale: [1.1, 1.15]}\n"));
  const std::string tiny = "  base_channels: 4\n  residual_blocks: 1\n  pose_width: 32\n"
                           "  zr_width: 32\n  joint_hidden: [32, 16]\n";
  write(d + "/tt.yaml", "model:\n  kind: transteleop\n" + tiny + "train: {batch_size: 4, threads: 1}\n");
  write(d + "/ro.yaml", "model:\n  kind: robotonly\n" + tiny + "train: {batch_size: 4, threads: 1}\n");
  const std::string cfg = write(
      d + "/ablation.yaml",
      "dataset: data.yaml\nepochs: 1\nseed: 2\nthreads: 1\n"
      "runs:\n  - {name: transteleop, config: tt.yaml}\n"
      "  - {name: nostn, config: tt.yaml, overrides: {model: {stn: false}}}\n"
      "  - {name: robotonly, config: ro.yaml}\n"
      "generalisation: [{name: big, dataset: shifted.yaml}]\nevaluate: {gallery: 2}\n");

  // Stopped at once: the first run keeps a checkpoint and no DONE.
  std::atomic<bool> stop{true};
  AblateOptions o;
  o.config_path = cfg;
  o.out_dir = d + "/out";
  o.log = nullptr;
  o.stop = &stop;
  EXPECT_FALSE(run_ablation(o).finished);
  EXPECT_TRUE(fs::exists(d + "/out/runs/transteleop/last.ckpt"));
  EXPECT_FALSE(fs::exists(d + "/out/runs/transteleop/DONE"));

  stop = false;
  const AblateResult r = run_ablation(o);
  ASSERT_TRUE(r.finished);
  for (const char* run : {"transteleop", "nostn", "robotonly"})
    EXPECT_TRUE(fs::exists(d + "/out/runs/" + run + "/DONE")) << run;
  const std::string md = testing::read_bytes(r.report_dir + "/report.md");
  EXPECT_NE(md.find("The paper's claims"), std::string::npos);
  EXPECT_NE(md.find("not measured"), std::string::npos);  // no GANteleop, no TeachNet
  EXPECT_NE(md.find("Generalisation"), std::string::npos);
  EXPECT_NE(md.find("figures/fig5c_joint_mae.png"), std::string::npos);
  EXPECT_TRUE(fs::exists(r.report_dir + "/figures/gallery_transteleop.png"));
  EXPECT_FALSE(fs::exists(r.report_dir + "/figures/gallery_robotonly.png")) << md;  // no decoder
  const std::vector<MetricRow> rows = read_metrics_csv(r.report_dir + "/metrics.csv");
  int main_rows = 0, big_rows = 0;
  for (const MetricRow& row : rows) {
    main_rows += row.run == "nostn";
    big_rows += row.run == "nostn@big";
  }
  EXPECT_GT(main_rows, 50);
  EXPECT_EQ(main_rows, big_rows);
  const std::string html = testing::read_bytes(r.report_dir + "/report.html");
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);

  // A rerun trains nothing and scores from the cache: the same metrics file.
  const std::string before = testing::read_bytes(r.report_dir + "/metrics.csv");
  const auto ckpt_time = fs::last_write_time(d + "/out/runs/nostn/last.ckpt");
  ASSERT_TRUE(run_ablation(o).finished);
  EXPECT_EQ(fs::last_write_time(d + "/out/runs/nostn/last.ckpt"), ckpt_time);
  EXPECT_EQ(testing::read_bytes(r.report_dir + "/metrics.csv"), before);

  // The same config named by another path (as from another working directory) reuses it: the
  // composed train configs' first line, which names the files, is not what must match.
  AblateOptions other = o;
  other.config_path = d + "/./ablation.yaml";
  ASSERT_TRUE(run_ablation(other).finished);
  EXPECT_EQ(testing::read_bytes(r.report_dir + "/metrics.csv"), before);

  // An edited config does not reuse the directory.
  write(cfg, testing::read_bytes(cfg) + "# edited\n");
  EXPECT_NE(error_of([&] { run_ablation(o); }).find("another config"), std::string::npos);
}

}  // namespace
}  // namespace transteleop
