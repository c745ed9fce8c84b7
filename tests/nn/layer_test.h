// One layer-test template, as ggml's test-backend-ops has one test_case for every op: a
// LayerCase describes a layer instance (its inputs' shapes and how to draw them, its parameters,
// how to run its forward and its backward), and the functions below make on it the checks every
// layer test makes.
//
// check_layer_gradients, in double:
//   1. Seeded random values from one Rng, in this order: the parameters, the inputs, one
//      upstream gradient r per output.
//   2. The analytic gradients: forward, then backward with dy = r, into input gradients that
//      hold garbage (the backward writes them) and zeroed parameter gradients (it adds to them).
//   3. loss = sum_k sum(y_k * r_k): central differences of every input and parameter coordinate
//      (a seeded sample of the larger tensors) against the analytic gradient.
//   4. The check can fail: the same differences against a backward wrong in one coordinate of
//      one gradient (its largest checked one, off by 0.1% of it plus 1e-6), each gradient in
//      turn, must not pass.
//   5. A second backward of the same forward leaves the input gradients as they are and
//      doubles the parameter gradients (inputs' written, parameters' accumulated), up to
//      round-off relative to the case's largest parameter gradient.
//
// run_path, expect_close and check_paths, for the float layer's fast kernels: the same instance
// on the same values in several ExecContexts (ctx.fast = false gives the reference loops;
// ctx.bf16, ctx.winograd, a forced conv backward, ...), forward and backward from zeroed
// gradients, every output and gradient within a tolerance of the reference's.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "nn/exec_context.h"
#include "nn/param.h"
#include "tests/nn/grad_check.h"

namespace transteleop::testing {

// Draws an input's values, in double (a float case casts them).
using Fill = std::function<TensorD(const Shape&, Rng*)>;

inline Fill uniform_fill(double lo = -1, double hi = 1) {
  return [lo, hi](const Shape& s, Rng* rng) { return random_tensor(s, rng, lo, hi); };
}

template <typename T>
struct LayerCase {
  struct Input {
    std::string name;
    Shape shape;
    Fill fill = uniform_fill();  // a case keeps values away from kinks with a fill of its own
  };
  std::string name;  // the instance, for failure messages
  std::vector<Input> inputs;
  std::vector<ParamRefT<T>> params;  // the layer's params(): drawn, their gradients checked
  // Draws the parameters (and any buffers) in order; unset: each param uniform in [-1, 1].
  std::function<void(Rng*)> init;
  // y = f(x), one or more outputs, resized by the forward. It keeps what the backward needs; the
  // x and y it was given stay alive and unchanged until then.
  std::function<void(ExecContext&, const std::vector<TensorT<T>>& x, std::vector<TensorT<T>>* y)>
      forward;
  // The backward of the last forward: writes dx (one per input, of its input's shape), adds
  // into the params' gradients.
  std::function<void(ExecContext&, const std::vector<TensorT<T>>& dy, std::vector<TensorT<T>>* dx)>
      backward;
};

// A case's drawn values: its inputs and one upstream gradient per output.
template <typename T>
struct CaseValues {
  std::vector<TensorT<T>> x, dy;
};

// Draws lc's parameters, then its inputs, then its upstream gradients (shaped by a forward in
// ctx), all from rng in that order.
template <typename T>
CaseValues<T> draw_values(LayerCase<T>& lc, ExecContext& ctx, Rng* rng) {
  if (lc.init) {
    lc.init(rng);
  } else {
    for (const ParamRefT<T>& p : lc.params)
      *p.value = tensor_cast<T>(random_tensor(p.value->shape(), rng));
  }
  CaseValues<T> v;
  for (const auto& in : lc.inputs) v.x.push_back(tensor_cast<T>(in.fill(in.shape, rng)));
  std::vector<TensorT<T>> y;
  lc.forward(ctx, v.x, &y);
  for (const TensorT<T>& yk : y) v.dy.push_back(tensor_cast<T>(random_tensor(yk.shape(), rng)));
  return v;
}

// Tensors of the shapes of x holding a value no gradient has, so a coordinate that a backward
// leaves unwritten (or adds to) shows.
template <typename T>
std::vector<TensorT<T>> garbage_like(const std::vector<TensorT<T>>& x) {
  std::vector<TensorT<T>> g;
  for (const TensorT<T>& xi : x) {
    g.emplace_back(xi.shape());
    g.back().fill(T(1e30));
  }
  return g;
}

// What one forward and backward of a case gave.
template <typename T>
struct PathRun {
  std::vector<TensorT<T>> y;      // the outputs
  std::vector<TensorT<T>> dx;     // the input gradients, in inputs' order
  std::vector<TensorT<T>> grads;  // the parameter gradients, in params' order
};

// One forward and backward of lc on v in ctx, from zeroed parameter gradients and garbage in
// the input gradients.
template <typename T>
PathRun<T> run_path(ExecContext& ctx, LayerCase<T>& lc, const CaseValues<T>& v) {
  PathRun<T> run;
  zero_grads(lc.params);
  lc.forward(ctx, v.x, &run.y);
  run.dx = garbage_like(v.x);
  lc.backward(ctx, v.dy, &run.dx);
  for (const ParamRefT<T>& p : lc.params) run.grads.push_back(*p.grad);
  return run;
}

// Every output and gradient of run within tol of ref's (max_rel_diff: relative to the largest
// value of ref's).
template <typename T>
void expect_close(const PathRun<T>& run, const PathRun<T>& ref, const LayerCase<T>& lc, double tol,
                  const std::string& what) {
  ASSERT_EQ(run.y.size(), ref.y.size()) << what;
  ASSERT_EQ(run.dx.size(), lc.inputs.size()) << what;
  ASSERT_EQ(run.grads.size(), lc.params.size()) << what;
  for (size_t k = 0; k < ref.y.size(); ++k)
    EXPECT_LT(max_rel_diff(run.y[k], ref.y[k]), tol) << what << ": output " << k;
  for (size_t i = 0; i < ref.dx.size(); ++i)
    EXPECT_LT(max_rel_diff(run.dx[i], ref.dx[i]), tol) << what << ": d" << lc.inputs[i].name;
  for (size_t j = 0; j < ref.grads.size(); ++j)
    EXPECT_LT(max_rel_diff(run.grads[j], ref.grads[j]), tol) << what << ": d" << lc.params[j].name;
}

// An ExecContext the case runs in, and how close to the reference it must come.
struct Path {
  std::string name;
  ExecContext* ctx;
  double tol = 0;  // max_rel_diff from the reference's results; unused for the reference
  // A test's own check right after the run (which kernel the forward took); may be empty.
  std::function<void()> then = nullptr;
};

// Draws lc's values (the reference shapes the upstream gradients), runs lc in every path and
// expects each path after the first within its tol of the first, the reference. Returns the
// runs in paths' order, for a test's own checks.
template <typename T>
std::vector<PathRun<T>> check_paths(LayerCase<T>& lc, Rng* rng, const std::vector<Path>& paths,
                                    const std::string& what = "") {
  TT_CHECK(!paths.empty(), "check_paths: no reference path");
  const CaseValues<T> v = draw_values(lc, *paths[0].ctx, rng);
  std::vector<PathRun<T>> runs;
  for (const Path& p : paths) {
    runs.push_back(run_path(*p.ctx, lc, v));
    if (p.then) p.then();
  }
  for (size_t i = 1; i < paths.size(); ++i)
    expect_close(runs[i], runs[0], lc, paths[i].tol,
                 what + " " + lc.name + ": " + paths[i].name + " against " + paths[0].name);
  return runs;
}

// Steps 1-5 of the header comment on lc in ctx. max_coords_per_var: how many coordinates of a
// larger tensor are sampled.
inline void check_layer_gradients(LayerCase<double>& lc, ExecContext& ctx, Rng* rng,
                                  int max_coords_per_var = 300) {
  SCOPED_TRACE(lc.name);
  // 1-2. Values and the analytic gradients.
  CaseValues<double> v = draw_values(lc, ctx, rng);
  const PathRun<double> run = run_path(ctx, lc, v);
  std::vector<GradVar> vars;
  for (size_t i = 0; i < lc.inputs.size(); ++i)
    vars.push_back({lc.inputs[i].name, &v.x[i], &run.dx[i]});
  for (size_t j = 0; j < lc.params.size(); ++j)
    vars.push_back({lc.params[j].name, lc.params[j].value, &run.grads[j]});

  // 3. Central differences of loss = sum_k sum(y_k * r_k).
  auto loss = [&] {
    std::vector<TensorD> y;
    lc.forward(ctx, v.x, &y);
    double s = 0;
    for (size_t k = 0; k < y.size(); ++k) s += dot(y[k], v.dy[k]);
    return s;
  };
  const std::vector<NumericGradient> numeric =
      numeric_gradients(vars, loss, rng, max_coords_per_var);
  EXPECT_GRADIENTS_OK(compare_gradients(vars, numeric));

  // 4. A backward wrong in one coordinate fails: the largest checked one, the hardest to see
  // in relative terms.
  for (size_t k = 0; k < vars.size(); ++k) {
    if (numeric[k].coords.empty()) continue;
    TensorD wrong = *vars[k].grad;
    int64_t at = numeric[k].coords[0];
    for (int64_t i : numeric[k].coords)
      if (std::abs(wrong[i]) > std::abs(wrong[at])) at = i;
    wrong[at] += 1e-3 * std::abs(wrong[at]) + 1e-6;
    std::vector<GradVar> wrong_vars = vars;
    wrong_vars[k].grad = &wrong;
    EXPECT_FALSE(compare_gradients(wrong_vars, numeric).passed)
        << "a backward wrong in " << vars[k].name << "[" << at << "] passes the check";
  }

  // 5. Input gradients written, parameter gradients accumulated.
  std::vector<TensorD> y, dx = garbage_like(v.x);
  zero_grads(lc.params);
  lc.forward(ctx, v.x, &y);
  lc.backward(ctx, v.dy, &dx);
  const std::vector<TensorD> dx_once = dx;
  std::vector<TensorD> grads_once;
  for (const ParamRefT<double>& p : lc.params) grads_once.push_back(*p.grad);
  lc.backward(ctx, v.dy, &dx);
  for (size_t i = 0; i < dx.size(); ++i)
    EXPECT_LE(max_rel_diff(dx[i], dx_once[i]), 1e-12)
        << "a second backward changed d" << lc.inputs[i].name
        << ": it must be written, not added to";
  // Relative to the largest parameter gradient of the case: a gradient that is zero up to
  // round-off (a bias in front of a BN) rounds differently when added onto itself.
  double scale = 1e-30;
  for (const TensorD& g : grads_once)
    for (int64_t i = 0; i < g.size(); ++i) scale = std::max(scale, 2 * std::abs(g[i]));
  for (size_t j = 0; j < lc.params.size(); ++j) {
    double diff = 0;
    for (int64_t i = 0; i < grads_once[j].size(); ++i)
      diff = std::max(diff, std::abs((*lc.params[j].grad)[i] - 2 * grads_once[j][i]));
    EXPECT_LE(diff / scale, 1e-12) << "a second backward did not add to d" << lc.params[j].name;
  }
}

// The case of a layer with the common interface, forward(ctx, x, &y, &cache) and
// backward(ctx, dy, cache, &dx), and params() where the layer has parameters. Every forward starts
// from a fresh cache: *cache when given (so that a test can look at what the last forward chose),
// else the case's own. L (and *cache) must outlive the case.
template <template <typename> class Layer, typename T>
LayerCase<T> unary_case(std::string name, Layer<T>& L, const Shape& x_shape,
                        Fill fill = uniform_fill(), typename Layer<T>::Cache* cache = nullptr) {
  using Cache = typename Layer<T>::Cache;
  auto owned = std::make_shared<Cache>();
  Cache* c = cache ? cache : owned.get();
  LayerCase<T> lc;
  lc.name = std::move(name);
  lc.inputs = {{"x", x_shape, std::move(fill)}};
  if constexpr (requires { L.params(); }) lc.params = L.params();
  lc.forward = [&L, c, owned](ExecContext& ctx, const std::vector<TensorT<T>>& x,
                              std::vector<TensorT<T>>* y) {
    *c = Cache{};
    y->resize(1);
    L.forward(ctx, x[0], &(*y)[0], c);
  };
  lc.backward = [&L, c, owned](ExecContext& ctx, const std::vector<TensorT<T>>& dy,
                               std::vector<TensorT<T>>* dx) {
    L.backward(ctx, dy[0], *c, &(*dx)[0]);
  };
  return lc;
}

// The case of a network piece that keeps its own working data (a block, a network):
// y = net.forward(ctx, x), a reference to its output, and net.backward(ctx, dy, &dx), with
// net.params(). forward, when given, runs in place of net.forward (a piece that takes more than
// x, such as a dropout's Rng). Each parameter is drawn uniform in [-0.8, 0.8]: weights of order 1
// keep the pre-activations spread out, away from the activations' kinks. net must outlive the
// case.
template <template <typename> class Net, typename T>
LayerCase<T> net_case(
    std::string name, Net<T>& net, const Shape& x_shape, Fill fill = uniform_fill(),
    std::type_identity_t<std::function<const TensorT<T>&(ExecContext&, const TensorT<T>&)>>
        forward = nullptr) {
  if constexpr (requires(ExecContext & ctx, const TensorT<T>& x) { net.forward(ctx, x); }) {
    if (!forward)
      forward = [&net](ExecContext& ctx, const TensorT<T>& x) -> const TensorT<T>& {
        return net.forward(ctx, x);
      };
  }
  TT_CHECK(forward != nullptr, "net_case: the net's forward takes more than x: give a forward");
  LayerCase<T> lc;
  lc.name = std::move(name);
  lc.inputs = {{"x", x_shape, std::move(fill)}};
  lc.params = net.params();
  lc.init = [params = lc.params](Rng* rng) {
    for (const ParamRefT<T>& p : params)
      *p.value = tensor_cast<T>(random_tensor(p.value->shape(), rng, -0.8, 0.8));
  };
  lc.forward = [forward = std::move(forward)](ExecContext& ctx, const std::vector<TensorT<T>>& x,
                                              std::vector<TensorT<T>>* y) {
    y->resize(1);
    (*y)[0] = forward(ctx, x[0]);
  };
  lc.backward = [&net](ExecContext& ctx, const std::vector<TensorT<T>>& dy,
                       std::vector<TensorT<T>>* dx) { net.backward(ctx, dy[0], &(*dx)[0]); };
  return lc;
}

}  // namespace transteleop::testing
