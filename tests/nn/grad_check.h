// Finite-difference gradient checking in double (test support).
// A test builds loss = sum(y * r) for a seeded random upstream gradient r, runs the backward
// with dy = r, and compares each analytic gradient coordinate (all of them for small tensors, a
// seeded sample otherwise) with the central difference
//   (loss(v + eps) - loss(v - eps)) / (2 eps).
// The layer tests do this through one template (tests/nn/layer_test.h); the network and model
// tests call check_gradients themselves.
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "nn/tensor.h"

namespace transteleop::testing {

using TensorD = TensorT<double>;

struct GradVar {
  std::string name;
  TensorD* value;       // perturbed in place (restored afterwards)
  const TensorD* grad;  // the analytic gradient at the unperturbed point
};

struct GradCheckResult {
  bool passed = true;
  double worst_ratio = 0;  // max |a - n| / (atol + rtol max(|a|, |n|)); pass when <= 1
  std::string worst;       // where the worst coordinate is, with both values
  int checked = 0;
};

// The central differences of loss at the coordinates checked for one GradVar.
struct NumericGradient {
  std::vector<int64_t> coords;  // all coordinates of a small tensor, a seeded sample otherwise
  std::vector<double> values;   // (loss(v + eps) - loss(v - eps)) / (2 eps) at each
};

// Per var, in order: draws the coordinates to check (every one when the var has at most
// max_coords_per_var), then evaluates the central difference at each.
inline std::vector<NumericGradient> numeric_gradients(const std::vector<GradVar>& vars,
                                                      const std::function<double()>& loss, Rng* rng,
                                                      int max_coords_per_var = 300,
                                                      double eps = 1e-6) {
  std::vector<NumericGradient> out;
  for (const GradVar& v : vars) {
    TT_CHECK(v.value->size() == v.grad->size(), "grad check: ", v.name, " value ", v.value->shape(),
             " grad ", v.grad->shape());
    const int64_t n = v.value->size();
    NumericGradient g;
    if (n <= max_coords_per_var) {
      for (int64_t i = 0; i < n; ++i) g.coords.push_back(i);
    } else {
      for (int i = 0; i < max_coords_per_var; ++i) g.coords.push_back(int64_t(rng->index(n)));
    }
    for (int64_t i : g.coords) {
      const double orig = (*v.value)[i];
      (*v.value)[i] = orig + eps;
      const double lp = loss();
      (*v.value)[i] = orig - eps;
      const double lm = loss();
      (*v.value)[i] = orig;
      g.values.push_back((lp - lm) / (2 * eps));
    }
    out.push_back(std::move(g));
  }
  return out;
}

// Each var's analytic gradient against its numeric one (numeric[k] belongs to vars[k]).
inline GradCheckResult compare_gradients(const std::vector<GradVar>& vars,
                                         const std::vector<NumericGradient>& numeric,
                                         double rtol = 1e-5, double atol = 1e-8) {
  TT_CHECK(vars.size() == numeric.size(), "grad check: ", vars.size(), " vars, ", numeric.size(),
           " numeric gradients");
  GradCheckResult res;
  for (size_t k = 0; k < vars.size(); ++k) {
    const GradVar& v = vars[k];
    for (size_t j = 0; j < numeric[k].coords.size(); ++j) {
      const int64_t i = numeric[k].coords[j];
      const double numeric_i = numeric[k].values[j];
      const double analytic = (*v.grad)[i];
      const double ratio = std::abs(analytic - numeric_i) /
                           (atol + rtol * std::max(std::abs(analytic), std::abs(numeric_i)));
      ++res.checked;
      if (ratio > res.worst_ratio) {
        res.worst_ratio = ratio;
        res.worst = v.name + "[" + std::to_string(i) + "]: analytic " + std::to_string(analytic) +
                    " numeric " + std::to_string(numeric_i);
      }
    }
  }
  res.passed = res.worst_ratio <= 1.0;
  return res;
}

inline GradCheckResult check_gradients(const std::vector<GradVar>& vars,
                                       const std::function<double()>& loss, Rng* rng,
                                       int max_coords_per_var = 300, double eps = 1e-6,
                                       double rtol = 1e-5, double atol = 1e-8) {
  return compare_gradients(vars, numeric_gradients(vars, loss, rng, max_coords_per_var, eps), rtol,
                           atol);
}

inline TensorD random_tensor(const Shape& s, Rng* rng, double lo = -1, double hi = 1) {
  TensorD t(s);
  for (int64_t i = 0; i < t.size(); ++i) t[i] = rng->uniform(lo, hi);
  return t;
}

template <typename T>
double dot(const TensorT<T>& a, const TensorT<T>& b) {
  TT_CHECK(a.size() == b.size(), "dot: sizes differ");
  double s = 0;
  for (int64_t i = 0; i < a.size(); ++i) s += double(a[i]) * double(b[i]);
  return s;
}

// Largest |a - b| relative to the largest |b| (the scale of the reference).
template <typename T>
double max_rel_diff(const TensorT<T>& a, const TensorT<T>& b) {
  TT_CHECK(a.shape() == b.shape(), "max_rel_diff: shapes ", a.shape(), " ", b.shape());
  double diff = 0, scale = 1e-30;
  for (int64_t i = 0; i < a.size(); ++i) {
    diff = std::max(diff, std::abs(double(a[i]) - double(b[i])));
    scale = std::max(scale, std::abs(double(b[i])));
  }
  return diff / scale;
}

}  // namespace transteleop::testing

#define EXPECT_GRADIENTS_OK(result)                                                          \
  do {                                                                                       \
    const auto& r_ = (result);                                                               \
    EXPECT_TRUE(r_.passed) << "worst ratio " << r_.worst_ratio << " at " << r_.worst << " (" \
                           << r_.checked << " coordinates)";                                 \
    EXPECT_GT(r_.checked, 0);                                                                \
  } while (0)
