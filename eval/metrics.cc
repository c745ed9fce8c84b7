#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/error.h"
#include "eval/keypoints.h"
#include "render/shadow_builtin.h"

namespace transteleop {

namespace {

constexpr int kJoints = 22;
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// The release joint names without the URDF prefix: "FFJ4" ... "THJ1".
std::vector<std::string> short_joint_names() {
  std::vector<std::string> names = shadow_release_joint_names();
  for (std::string& n : names) n = n.substr(3);
  return names;
}

std::string origin_of(const SplitPredictions& p) {
  return str("predictions of '", p.checkpoint, "' on '", p.data_dir, "' split '", p.split, "'");
}

// 0.1 -> "0_1": a threshold as it appears in a metric name.
std::string threshold_name(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", t);
  std::string s = buf;
  std::replace(s.begin(), s.end(), '.', '_');
  return s;
}

void check_options(const MetricsOptions& o) {
  if (o.curve_points < 2)
    throw Error(str("metrics: curve_points must be >= 2, found ", o.curve_points));
  if (!(o.joint_range_rad > 0))
    throw Error(str("metrics: joint_range_rad must be > 0, found ", o.joint_range_rad));
  if (!(o.keypoint_range_mm > 0))
    throw Error(str("metrics: keypoint_range_mm must be > 0, found ", o.keypoint_range_mm));
}

void check_errors(const FrameErrors& e) {
  const size_t n = size_t(e.frames);
  TT_CHECK(e.frames > 0 && e.joint_names.size() == size_t(kJoints) &&
               e.abs_joint_error_rad.size() == n * kJoints &&
               e.max_joint_error_17_rad.size() == n && e.max_joint_error_22_rad.size() == n &&
               e.max_keypoint_axis_error_mm.size() == n && e.max_keypoint_error_mm.size() == n &&
               e.mean_keypoint_error_mm.size() == n &&
               (e.image_error_mm.empty() || e.image_error_mm.size() == n),
           "inconsistent FrameErrors of ", e.frames, " frames");
}

// A scalar's definition: the per-frame column it is the mean of.
struct MetricDef {
  std::string name, unit;
  std::vector<double> column;  // (frames)
};

std::vector<double> scaled(const std::vector<double>& x, double s) {
  std::vector<double> y(x.size());
  for (size_t i = 0; i < x.size(); ++i) y[i] = s * x[i];
  return y;
}

// Per frame, max(0, 1 - e / range): its mean is the normalised area under the step curve.
std::vector<double> area_column(const std::vector<double>& error, double range) {
  std::vector<double> y(error.size());
  for (size_t i = 0; i < error.size(); ++i) y[i] = std::max(0.0, 1.0 - error[i] / range);
  return y;
}

std::vector<double> below_column(const std::vector<double>& error, double t) {
  std::vector<double> y(error.size());
  for (size_t i = 0; i < error.size(); ++i) y[i] = error[i] < t ? 1.0 : 0.0;
  return y;
}

// Per frame, the mean absolute error over the joints in `joints`.
std::vector<double> mean_joint_column(const FrameErrors& e, const std::vector<int>& joints) {
  std::vector<double> y(size_t(e.frames));
  for (int64_t i = 0; i < e.frames; ++i) {
    double sum = 0;
    for (int j : joints) sum += e.abs_joint_error_rad[size_t(i * kJoints + j)];
    y[size_t(i)] = sum / double(joints.size());
  }
  return y;
}

std::vector<int> all_joint_indices() {
  std::vector<int> j(kJoints);
  for (int i = 0; i < kJoints; ++i) j[size_t(i)] = i;
  return j;
}

// Every scalar of metrics.h, in RunMetrics::metrics order.
std::vector<MetricDef> metric_defs(const FrameErrors& e, const MetricsOptions& o) {
  check_options(o);
  check_errors(e);
  std::vector<MetricDef> defs;
  const std::vector<double> mean17 = mean_joint_column(e, paper_joint_indices());
  const std::vector<double> mean22 = mean_joint_column(e, all_joint_indices());
  defs.push_back({"mean_abs_joint_error_17_rad", "rad", mean17});
  defs.push_back({"mean_abs_joint_error_22_rad", "rad", mean22});
  defs.push_back({"mean_abs_joint_error_17_deg", "deg", scaled(mean17, kDegPerRad)});
  defs.push_back({"mean_abs_joint_error_22_deg", "deg", scaled(mean22, kDegPerRad)});
  defs.push_back(
      {"auc_max_joint_17", "1", area_column(e.max_joint_error_17_rad, o.joint_range_rad)});
  defs.push_back(
      {"auc_max_joint_22", "1", area_column(e.max_joint_error_22_rad, o.joint_range_rad)});
  defs.push_back({"auc_max_keypoint_axis", "1",
                  area_column(e.max_keypoint_axis_error_mm, o.keypoint_range_mm)});
  defs.push_back({"auc_max_keypoint_euclidean", "1",
                  area_column(e.max_keypoint_error_mm, o.keypoint_range_mm)});
  for (const char* set : {"17", "22"}) {
    const std::vector<double>& max_error =
        std::string(set) == "17" ? e.max_joint_error_17_rad : e.max_joint_error_22_rad;
    for (double t : o.joint_fraction_thresholds_rad) {
      std::string name = "frac_max_joint_";
      name += set;
      name += "_below_";
      name += threshold_name(t);
      name += "_rad";
      defs.push_back({name, "1", below_column(max_error, t)});
    }
  }
  defs.push_back({"mean_keypoint_error_mm", "mm", e.mean_keypoint_error_mm});
  if (!e.image_error_mm.empty()) defs.push_back({"image_error_mm", "mm", e.image_error_mm});
  for (const char* unit : {"rad", "deg"}) {
    const double s = std::string(unit) == "rad" ? 1.0 : kDegPerRad;
    for (int j = 0; j < kJoints; ++j) {
      std::vector<double> column(size_t(e.frames));
      for (int64_t i = 0; i < e.frames; ++i)
        column[size_t(i)] = s * e.abs_joint_error_rad[size_t(i * kJoints + j)];
      std::string name = "mae_";
      name += unit;
      name += "_";
      name += e.joint_names[size_t(j)];
      defs.push_back({name, unit, std::move(column)});
    }
  }
  return defs;
}

MetricDef find_def(std::vector<MetricDef> defs, const std::string& name) {
  for (MetricDef& d : defs)
    if (d.name == name) return std::move(d);
  throw Error(str("metric '", name, "' is not one of the ", defs.size(), " metrics (e.g. '",
                  defs.front().name,
                  "', 'mae_rad_FFJ3'; image_error_mm only for a model with a decoder)"));
}

double mean_of(const std::vector<double>& x) {
  double sum = 0;
  for (double v : x) sum += v;
  return sum / double(x.size());
}

Curve make_curve(const std::string& name, const std::string& unit, const std::vector<double>& error,
                 double range, const MetricsOptions& o, const Metric& auc) {
  Curve c;
  c.name = name;
  c.unit = unit;
  const int points = o.curve_points;
  for (int p = 0; p < points; ++p) c.threshold.push_back(range * double(p) / double(points - 1));
  // bin[i]: the first point whose threshold exceeds frame i's error; the frame counts from there.
  std::vector<int32_t> bin(error.size());
  std::vector<int64_t> count(size_t(points) + 1, 0);
  for (size_t i = 0; i < error.size(); ++i) {
    bin[i] = int32_t(std::upper_bound(c.threshold.begin(), c.threshold.end(), error[i]) -
                     c.threshold.begin());
    ++count[size_t(bin[i])];
  }
  int64_t below = 0;
  for (int p = 0; p < points; ++p) {
    below += count[size_t(p)];
    c.fraction.push_back(double(below) / double(error.size()));
  }
  for (const Interval& in : bootstrap_curve_intervals(bin, points, o.bootstrap)) {
    c.fraction_lo.push_back(in.lo);
    c.fraction_hi.push_back(in.hi);
  }
  c.auc = auc;
  return c;
}

}  // namespace

const Metric* RunMetrics::find(const std::string& name) const {
  for (const Metric& m : metrics)
    if (m.name == name) return &m;
  return nullptr;
}

std::vector<int> paper_joint_indices() {
  std::vector<int> joints;
  const std::vector<std::string> names = short_joint_names();
  for (int j = 0; j < kJoints; ++j)
    if (!names[size_t(j)].ends_with("J1")) joints.push_back(j);
  return joints;
}

FrameErrors compute_frame_errors(const SplitPredictions& p, const MetricsOptions& o) {
  check_options(o);
  const std::string origin = origin_of(p);
  if (p.joints != kJoints)
    throw Error(str(origin, ": field 'joints' is ", p.joints, "; expected ", kJoints,
                    " (docs/paper_facts.md section 3)"));
  if (p.frames < 1)
    throw Error(str(origin, ": field 'frames' is ", p.frames, "; expected at least 1 frame"));
  const std::vector<std::string> names = short_joint_names();
  if (p.joint_names.size() != size_t(kJoints))
    throw Error(str(origin, ": field 'joint_names' has ", p.joint_names.size(), " names; expected ",
                    kJoints));
  for (int j = 0; j < kJoints; ++j) {
    const std::string& n = p.joint_names[size_t(j)];
    if (n != names[size_t(j)] && n != "rh_" + names[size_t(j)])
      throw Error(str(origin, ": field 'joint_names'[", j, "] is '", n, "'; expected '",
                      names[size_t(j)], "' (docs/paper_facts.md section 3 order)"));
  }
  const size_t values = size_t(p.frames) * kJoints;
  for (const auto& [field, v] :
       {std::pair<const char*, const std::vector<float>*>{"predicted", &p.predicted},
        {"truth", &p.truth}}) {
    if (v->size() != values)
      throw Error(str(origin, ": field '", field, "' has ", v->size(),
                      " values; expected frames x joints = ", p.frames, " x ", kJoints, " = ",
                      values));
    for (size_t i = 0; i < values; ++i)
      if (!std::isfinite((*v)[i]))
        throw Error(str(origin, ": field '", field, "' of frame ", i / kJoints, ", joint ",
                        names[i % kJoints], " is ", (*v)[i], "; expected a finite angle in rad"));
  }
  if (!p.image_error_mm.empty()) {
    if (p.image_error_mm.size() != size_t(p.frames))
      throw Error(str(origin, ": field 'image_error_mm' has ", p.image_error_mm.size(),
                      " values; expected ", p.frames, " (one per frame) or none"));
    for (size_t i = 0; i < p.image_error_mm.size(); ++i)
      if (!std::isfinite(p.image_error_mm[i]) || p.image_error_mm[i] < 0)
        throw Error(str(origin, ": field 'image_error_mm' of frame ", i, " is ",
                        p.image_error_mm[i], "; expected a finite error >= 0 mm"));
  }

  FrameErrors e;
  e.frames = p.frames;
  e.joint_names = names;
  e.image_error_mm = p.image_error_mm;
  e.abs_joint_error_rad.resize(values);
  for (size_t i = 0; i < values; ++i)
    e.abs_joint_error_rad[i] = std::abs(double(p.predicted[i]) - double(p.truth[i]));
  const KeypointModel model(o.robot);
  KeypointScratch scratch;
  Keypoints kp_pred, kp_true;
  double pred[kJoints], truth[kJoints];
  for (int64_t i = 0; i < p.frames; ++i) {
    for (int j = 0; j < kJoints; ++j) {
      pred[j] = p.predicted[size_t(i * kJoints + j)];
      truth[j] = p.truth[size_t(i * kJoints + j)];
    }
    model.keypoints(pred, &scratch, &kp_pred);
    model.keypoints(truth, &scratch, &kp_true);
    const KeypointErrors k = keypoint_errors(kp_pred, kp_true);
    e.max_keypoint_axis_error_mm.push_back(k.max_axis_mm);
    e.max_keypoint_error_mm.push_back(k.max_euclidean_mm);
    e.mean_keypoint_error_mm.push_back(k.mean_euclidean_mm);
  }
  recompute_max_joint_errors(&e);
  return e;
}

void recompute_max_joint_errors(FrameErrors* e) {
  const std::vector<int> paper = paper_joint_indices();
  e->max_joint_error_17_rad.assign(size_t(e->frames), 0.0);
  e->max_joint_error_22_rad.assign(size_t(e->frames), 0.0);
  for (int64_t i = 0; i < e->frames; ++i) {
    const double* row = &e->abs_joint_error_rad[size_t(i * kJoints)];
    for (int j = 0; j < kJoints; ++j)
      e->max_joint_error_22_rad[size_t(i)] = std::max(e->max_joint_error_22_rad[size_t(i)], row[j]);
    for (int j : paper)
      e->max_joint_error_17_rad[size_t(i)] = std::max(e->max_joint_error_17_rad[size_t(i)], row[j]);
  }
}

RunMetrics summarize_metrics(const FrameErrors& e, const MetricsOptions& o) {
  const std::vector<MetricDef> defs = metric_defs(e, o);
  std::vector<const std::vector<double>*> columns;
  for (const MetricDef& d : defs) columns.push_back(&d.column);
  const std::vector<Interval> intervals = bootstrap_mean_intervals(columns, o.bootstrap);
  RunMetrics r;
  r.frames = e.frames;
  for (size_t m = 0; m < defs.size(); ++m)
    r.metrics.push_back(
        {defs[m].name, defs[m].unit, mean_of(defs[m].column), intervals[m].lo, intervals[m].hi});
  r.max_joint_17 = make_curve("max_joint_17", "rad", e.max_joint_error_17_rad, o.joint_range_rad, o,
                              *r.find("auc_max_joint_17"));
  r.max_joint_22 = make_curve("max_joint_22", "rad", e.max_joint_error_22_rad, o.joint_range_rad, o,
                              *r.find("auc_max_joint_22"));
  r.max_keypoint_axis = make_curve("max_keypoint_axis", "mm", e.max_keypoint_axis_error_mm,
                                   o.keypoint_range_mm, o, *r.find("auc_max_keypoint_axis"));
  r.max_keypoint_euclidean =
      make_curve("max_keypoint_euclidean", "mm", e.max_keypoint_error_mm, o.keypoint_range_mm, o,
                 *r.find("auc_max_keypoint_euclidean"));
  r.joint_names = e.joint_names;
  r.paper_joint.assign(kJoints, false);
  for (int j : paper_joint_indices()) r.paper_joint[size_t(j)] = true;
  for (const std::string& n : e.joint_names) {
    r.joint_mae_rad.push_back(*r.find("mae_rad_" + n));
    r.joint_mae_deg.push_back(*r.find("mae_deg_" + n));
  }
  return r;
}

RunMetrics compute_metrics(const SplitPredictions& p, const MetricsOptions& o) {
  RunMetrics r = summarize_metrics(compute_frame_errors(p, o), o);
  r.checkpoint = p.checkpoint;
  r.model_kind = p.model_kind;
  r.data_dir = p.data_dir;
  r.split = p.split;
  r.global_step = p.global_step;
  return r;
}

std::vector<std::string> metric_names(const FrameErrors& e, const MetricsOptions& o) {
  std::vector<std::string> names;
  for (const MetricDef& d : metric_defs(e, o)) names.push_back(d.name);
  return names;
}

std::vector<double> metric_column(const FrameErrors& e, const std::string& name,
                                  const MetricsOptions& o) {
  return std::move(find_def(metric_defs(e, o), name).column);
}

Metric paired_difference(const FrameErrors& a, const FrameErrors& b, const std::string& name,
                         const MetricsOptions& o) {
  if (a.frames != b.frames)
    throw Error(str("paired difference of '", name, "': the runs have ", a.frames, " and ",
                    b.frames, " frames; a paired comparison needs the same frames"));
  const MetricDef da = find_def(metric_defs(a, o), name);
  const MetricDef db = find_def(metric_defs(b, o), name);
  std::vector<double> d(da.column.size());
  for (size_t i = 0; i < d.size(); ++i) d[i] = da.column[i] - db.column[i];
  const Interval in = bootstrap_mean_intervals({&d}, o.bootstrap)[0];
  return {name, da.unit, mean_of(d), in.lo, in.hi};
}

}  // namespace transteleop
