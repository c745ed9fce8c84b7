#include "eval/run_evaluation.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/plot/plot.h"
#include "core/progress.h"
#include "eval/report_doc.h"
#include "train/data/pair_dataset.h"

namespace transteleop {

namespace fs = std::filesystem;

namespace {

plot::GridImage grid_image(const std::vector<float>& pixels) {
  plot::GridImage g;
  g.rows = g.cols = 96;
  g.pixels = pixels;
  return g;
}

// The paper's Fig. 2 (right) for this run: one row per gallery frame, the columns the model has.
void write_gallery(const std::string& path, const SplitPredictions& p) {
  plot::ImageGrid grid;
  grid.title = p.model_kind + " at step " + std::to_string(p.global_step);
  const bool warped = !p.gallery.front().warped_human.empty();
  grid.column_titles = {"input"};
  if (warped) grid.column_titles.push_back("STN-warped");
  grid.column_titles.push_back("generated");
  grid.column_titles.push_back("ground truth");
  for (const GalleryFrame& f : p.gallery) {
    plot::ImageGridRow row;
    row.label = p.split + " frame " + std::to_string(f.frame);
    row.images.push_back(grid_image(f.human));
    if (warped) row.images.push_back(grid_image(f.warped_human));
    row.images.push_back(grid_image(f.generated_robot));
    row.images.push_back(grid_image(f.true_robot));
    grid.rows.push_back(std::move(row));
  }
  grid.cell_px = 160;
  plot::write_image_grid(path, grid);
}


// run.txt: "key value" lines.
std::string run_text(const RunMetrics& m) {
  std::ostringstream s;
  s << "model_kind " << m.model_kind << "\nglobal_step " << m.global_step << "\ncheckpoint "
    << m.checkpoint << "\ndata_dir " << m.data_dir << "\nsplit " << m.split << "\n";
  return s.str();
}

void read_run_text(const std::string& path, RunMetrics* m) {
  std::ifstream f(path);
  if (!f) throw Error(str("'", path, "': cannot open"));
  std::string key;
  while (f >> key) {
    std::string value;
    std::getline(f >> std::ws, value);
    if (key == "model_kind") m->model_kind = value;
    else if (key == "global_step") m->global_step = std::stoll(value);
  }
}

}  // namespace

std::vector<int64_t> gallery_frame_indices(int64_t frames, int count) {
  std::vector<int64_t> out;
  for (int i = 0; i < count && i < frames; ++i) out.push_back(int64_t(i) * frames / count);
  return out;
}

std::string resolve_run_checkpoint(const std::string& run, const std::string& checkpoint_name) {
  if (fs::is_regular_file(run)) return run;
  if (!fs::is_directory(run))
    throw Error(str("run '", run, "': no such run directory or checkpoint file"));
  const std::string ckpt = (fs::path(run) / checkpoint_name).string();
  if (!fs::is_regular_file(ckpt))
    throw Error(str("run '", run, "': no ", checkpoint_name,
                    " in it (has it finished an epoch? `transteleop train` writes best.ckpt at "
                    "each epoch end)"));
  return ckpt;
}

RunEvaluation evaluate_run(const RunEvaluationOptions& o) {
  RunEvaluation r;
  r.checkpoint = resolve_run_checkpoint(o.run, o.checkpoint_name);
  r.label = !o.label.empty() ? o.label
            : fs::is_directory(o.run) ? fs::path(o.run).lexically_normal().filename().string()
                                      : fs::path(o.run).stem().string();
  if (r.label.empty()) r.label = fs::path(o.run).lexically_normal().parent_path().filename().string();

  std::string entry;
  if (!o.cache_dir.empty()) {
    entry = (fs::path(o.cache_dir) / (checkpoint_digest(r.checkpoint) + "-" +
                                      split_fingerprint(o.data_dir, o.split)))
                .string();
    if (!o.read_cache) fs::remove_all(entry);
    if (fs::is_regular_file(entry + "/frame_errors.csv") && fs::is_regular_file(entry + "/run.txt")) {
      r.errors = read_frame_errors_csv(entry + "/frame_errors.csv");
      r.metrics = summarize_metrics(r.errors, o.metrics);
      read_run_text(entry + "/run.txt", &r.metrics);
      r.metrics.checkpoint = r.checkpoint;
      r.metrics.data_dir = o.data_dir;
      r.metrics.split = o.split;
      r.metrics.run = r.label;
      if (fs::is_regular_file(entry + "/gallery.png")) r.gallery_png = fs::absolute(entry + "/gallery.png").string();
      r.from_cache = true;
      if (o.log) std::fprintf(o.log, "evaluate %s: cached (%s)\n", r.label.c_str(), entry.c_str());
      return r;
    }
  }

  PredictOptions p;
  p.checkpoint = r.checkpoint;
  p.data_dir = o.data_dir;
  p.split = o.split;
  p.threads = o.threads;
  {
    PairDatasetOptions dopt;
    dopt.split = o.split;
    dopt.storage = PairDatasetOptions::Storage::kStream;
    p.gallery_frames = gallery_frame_indices(PairDataset(o.data_dir, dopt).size(), o.gallery_frames);
  }
  std::unique_ptr<ProgressBar> bar;
  p.progress = [&](int64_t done, int64_t all) {
    if (!o.log) return;
    if (!bar) bar = std::make_unique<ProgressBar>("evaluate " + r.label, all, "frames", o.log);
    bar->advance(done - bar->done());
  };
  const SplitPredictions predictions = predict_split(p);
  if (bar) bar->finish();
  r.errors = compute_frame_errors(predictions, o.metrics);
  r.metrics = summarize_metrics(r.errors, o.metrics);
  r.metrics.run = r.label;
  r.metrics.checkpoint = r.checkpoint;
  r.metrics.model_kind = predictions.model_kind;
  r.metrics.data_dir = o.data_dir;
  r.metrics.split = o.split;
  r.metrics.global_step = predictions.global_step;
  const bool has_gallery = !predictions.gallery.empty() && !predictions.gallery.front().generated_robot.empty();
  if (!entry.empty()) {
    fs::create_directories(entry);
    if (has_gallery) write_gallery(entry + "/gallery.png", predictions);
    write_frame_errors_csv(entry + "/frame_errors.csv", r.errors);
    write_text_atomically(entry + "/run.txt", run_text(r.metrics));  // last: marks the entry complete
    if (has_gallery) r.gallery_png = fs::absolute(entry + "/gallery.png").string();
  } else if (has_gallery) {
    const std::string tmp = (fs::temp_directory_path() / ("tt-gallery-" + r.label + ".png")).string();
    write_gallery(tmp, predictions);
    r.gallery_png = tmp;
  }
  return r;
}

}  // namespace transteleop
