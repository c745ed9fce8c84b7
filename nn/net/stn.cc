#include "nn/net/stn.h"

#include "nn/layers/tensor_ops.h"

namespace transteleop {

namespace {
int loc_features(int s) {
  const int a = (s - 7 + 1) / 2;  // conv7 (no pad), pool 2
  const int b = (a - 5 + 1) / 2;  // conv5, pool 2
  TT_CHECK(b > 0, "STN input size ", s, " too small");
  return 10 * b * b;
}
}  // namespace

Stn::Stn(int s)
    : image_size(s),
      loc1(1, 8, 7, 1, 0, true),
      loc2(8, 10, 5, 1, 0, true),
      fc1({.in = loc_features(s), .out = 256, .act = Activation::kReLU}),
      fc2({.in = 256, .out = 32, .act = Activation::kReLU}),
      fc3({.in = 32, .out = 6}),
      grid(s, s) {}

void Stn::init_identity() {
  fc3.layer.W.zero();
  const float id[6] = {1, 0, 0, 0, 1, 0};
  for (int k = 0; k < 6; ++k) fc3.layer.b[k] = id[k];
}

const Tensor& Stn::forward(ExecContext& ctx, const Tensor& x) {
  loc1.forward(ctx, x, &c1_, &loc1_cache_);
  pool.forward(ctx, c1_, &p1_, &pool1_cache_);
  activation_forward(ctx, Activation::kReLU, &p1_);
  loc2.forward(ctx, p1_, &c2_, &loc2_cache_);
  pool.forward(ctx, c2_, &p2_, &pool2_cache_);
  activation_forward(ctx, Activation::kReLU, &p2_);
  flatten_forward(p2_, &flat_);
  const Tensor& h1 = fc1.forward(ctx, flat_);
  const Tensor& h2 = fc2.forward(ctx, h1);
  theta_.copy_from(fc3.forward(ctx, h2));
  grid.forward(ctx, theta_, &grid_);
  sampler.forward(ctx, x, grid_, &out_, &sampler_cache_);
  return out_;
}

void Stn::backward(ExecContext& ctx, const Tensor& dy) {
  sampler.backward(ctx, dy, sampler_cache_, nullptr, &g_grid_);
  grid.backward(ctx, g_grid_, &g_theta_);
  fc3.backward(ctx, g_theta_, &g_h2_);
  fc2.backward(ctx, g_h2_, &g_h1_);
  fc1.backward(ctx, g_h1_, &g_flat_);
  reshape_forward(g_flat_, p2_.shape(), &g_p2_);
  activation_backward(ctx, Activation::kReLU, p2_, g_p2_, &g_p2_);
  pool.backward(ctx, g_p2_, pool2_cache_, &g_c2_);
  loc2.backward(ctx, g_c2_, loc2_cache_, &g_p1_);
  activation_backward(ctx, Activation::kReLU, p1_, g_p1_, &g_p1_);
  pool.backward(ctx, g_p1_, pool1_cache_, &g_c1_);
  loc1.backward(ctx, g_c1_, loc1_cache_, nullptr);
}

std::vector<ParamRef> Stn::params() {
  std::vector<ParamRef> p;
  append_params("loc1.", loc1.params(), &p);
  append_params("loc2.", loc2.params(), &p);
  append_params("fc1.", fc1.params(), &p);
  append_params("fc2.", fc2.params(), &p);
  append_params("fc3.", fc3.params(), &p);
  return p;
}

}  // namespace transteleop
