#include "runtime/hand_postprocess.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/text_match.h"

namespace transteleop {
namespace {

// The smoothing factor of an exponential low-pass with cutoff f_hz sampled dt_s apart.
double smoothing_factor(double cutoff_hz, double dt_s) {
  const double tau_s = 1.0 / (2.0 * std::numbers::pi * cutoff_hz);
  return 1.0 / (1.0 + tau_s / dt_s);
}

int joint_index(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end())
    throw Error(str("hand post-processing: coupled joint '", name,
                    "' is not one of the model's joints", did_you_mean(name, names)));
  return int(it - names.begin());
}

}  // namespace

void validate_hand_postprocess(const HandPostprocessConfig& c) {
  const OneEuroOptions& f = c.one_euro;
  if (!std::isfinite(f.min_cutoff_hz) || f.min_cutoff_hz <= 0.0)
    throw Error(str("one_euro.min_cutoff_hz = ", f.min_cutoff_hz, ", expected a positive number"));
  if (!std::isfinite(f.d_cutoff_hz) || f.d_cutoff_hz <= 0.0)
    throw Error(str("one_euro.d_cutoff_hz = ", f.d_cutoff_hz, ", expected a positive number"));
  if (!std::isfinite(f.beta) || f.beta < 0.0)
    throw Error(str("one_euro.beta = ", f.beta, ", expected a number >= 0"));
  if (!std::isfinite(c.max_step_rad) || c.max_step_rad < 0.0)
    throw Error(str("max_step_rad = ", c.max_step_rad, ", expected a number >= 0 (0: no cap)"));
  for (const auto& [j1, j2] : c.coupled_j1_j2)
    if (j1 == j2) throw Error(str("coupling.pairs: [", j1, ", ", j2, "] names one joint twice"));
}

HandPostprocessConfig read_hand_postprocess_config(ConfigReader s) {
  HandPostprocessConfig c;
  ConfigReader f = s.section("one_euro");
  c.one_euro.enabled = f.get("enabled", c.one_euro.enabled);
  c.one_euro.min_cutoff_hz = f.get("min_cutoff_hz", c.one_euro.min_cutoff_hz);
  c.one_euro.beta = f.get("beta", c.one_euro.beta);
  c.one_euro.d_cutoff_hz = f.get("d_cutoff_hz", c.one_euro.d_cutoff_hz);
  f.finish();

  ConfigReader k = s.section("coupling");
  c.coupling = k.get("enabled", c.coupling);
  std::vector<std::vector<std::string>> fallback;
  for (const auto& [j1, j2] : c.coupled_j1_j2) fallback.push_back({j1, j2});
  const auto pairs = k.get<std::vector<std::vector<std::string>>>("pairs", fallback);
  c.coupled_j1_j2.clear();
  for (const std::vector<std::string>& p : pairs) {
    if (p.size() != 2)
      throw Error(str(k.where(), ": key 'pairs' expects [J1, J2] joint-name pairs, found one of ",
                      p.size(), " names"));
    c.coupled_j1_j2.emplace_back(p[0], p[1]);
  }
  k.finish();

  c.max_step_rad = s.get("max_step_rad", c.max_step_rad);
  s.finish();
  s.check([&] { validate_hand_postprocess(c); });
  return c;
}

double OneEuroFilter::filter(double x, double dt_s) {
  if (!initialized_) {
    initialized_ = true;
    x_hat_ = x;
    dx_hat_ = 0.0;
    return x_hat_;
  }
  const double dx = (x - x_hat_) / dt_s;
  dx_hat_ += smoothing_factor(options_.d_cutoff_hz, dt_s) * (dx - dx_hat_);
  const double cutoff_hz = options_.min_cutoff_hz + options_.beta * std::abs(dx_hat_);
  x_hat_ += smoothing_factor(cutoff_hz, dt_s) * (x - x_hat_);
  return x_hat_;
}

HandPostprocess::HandPostprocess(const HandPostprocessConfig& config,
                                 std::vector<std::string> joint_names,
                                 std::vector<double> lower_rad, std::vector<double> upper_rad)
    : config_(config),
      names_(std::move(joint_names)),
      lower_(std::move(lower_rad)),
      upper_(std::move(upper_rad)) {
  validate_hand_postprocess(config_);
  const size_t n = names_.size();
  if (n == 0) throw Error("hand post-processing: the model has no joints");
  if (lower_.size() != n || upper_.size() != n)
    throw Error(str("hand post-processing: ", n, " joint names but ", lower_.size(), " lower and ",
                    upper_.size(), " upper limits"));
  for (size_t j = 0; j < n; ++j)
    if (!std::isfinite(lower_[j]) || !std::isfinite(upper_[j]) || lower_[j] > upper_[j])
      throw Error(str("hand post-processing: joint '", names_[j], "' has limits [", lower_[j], ", ",
                      upper_[j], "], expected finite lower <= upper"));
  if (config_.coupling)
    for (const auto& [j1, j2] : config_.coupled_j1_j2)
      coupled_.emplace_back(joint_index(names_, j1), joint_index(names_, j2));
  filters_.assign(n, OneEuroFilter(config_.one_euro));
  target_.assign(n, 0.0);
  command_.assign(n, 0.0);
}

void HandPostprocess::reset() {
  for (OneEuroFilter& f : filters_) f.reset();
  has_command_ = false;
  has_time_ = false;
}

void HandPostprocess::clamp_to_limits(std::vector<double>* q) const {
  for (size_t j = 0; j < q->size(); ++j) (*q)[j] = std::clamp((*q)[j], lower_[j], upper_[j]);
}

bool HandPostprocess::process(const float* raw_rad, double time_s) {
  const int n = joints();
  for (int j = 0; j < n; ++j)
    if (!std::isfinite(raw_rad[j])) return false;
  if (!std::isfinite(time_s) || (has_time_ && !(time_s > last_time_s_))) return false;
  const double dt_s = has_time_ ? time_s - last_time_s_ : 0.0;
  has_time_ = true;
  last_time_s_ = time_s;

  // 1. Filter.
  for (int j = 0; j < n; ++j)
    target_[j] = config_.one_euro.enabled ? filters_[j].filter(raw_rad[j], dt_s) : raw_rad[j];
  // 2.-3. Limits, coupling, limits.
  clamp_to_limits(&target_);
  for (const auto& [j1, j2] : coupled_) {
    if (target_[j1] > target_[j2]) {
      const double half_j0 = 0.5 * (target_[j1] + target_[j2]);
      target_[j1] = target_[j2] = half_j0;
    }
  }
  clamp_to_limits(&target_);
  // 4. The change cap from the last command.
  const double cap = config_.max_step_rad;
  for (int j = 0; j < n; ++j) {
    command_[j] = (has_command_ && cap > 0.0)
                      ? std::clamp(target_[j], command_[j] - cap, command_[j] + cap)
                      : target_[j];
  }
  has_command_ = true;
  return true;
}

}  // namespace transteleop
