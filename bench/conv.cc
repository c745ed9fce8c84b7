// bench/conv: the compact Transteleop step's eight 3x3 stride-2 layers (the encoder's
// downsampling convs, the decoder's deconvs), batch 32, forward + backward, with the backward on
// oneDNN's primitives and on im2col + sgemm, measured side by side: the two run alternately,
// layer by layer, so the machine's drift hits both alike. Prints per-layer medians and their
// ratio, and which of the two ExecContext::ConvBackward::kAuto takes on this CPU. Then the
// residual blocks' conv (512 -> 512, 3x3 stride 1 on the padded 8x8 maps) on our Winograd
// kernels with each output tile, F(2x2, 3x3) and F(3x3, 3x3), alternating the same way (CPUs
// below AVX-512; oneDNN's own Winograd runs there otherwise).
//
//   bench_conv [--threads 1,2] [--rounds 12] [--batch 32]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "core/rng.h"
#include "nn/kernels/conv_primitive.h"
#include "nn/kernels/winograd.h"
#include "nn/layers/conv2d.h"
#include "nn/layers/conv_transpose2d.h"

using namespace transteleop;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct LayerShape {
  int in_channels, out_channels, size;  // input maps size x size
  bool transposed;
};

// The compact (and paper) variant's stride-2 layers, docs/paper_facts.md §1.
const LayerShape kLayers[] = {{32, 64, 96, false},  {64, 128, 48, false}, {128, 256, 24, false},
                              {256, 512, 12, false}, {512, 256, 6, true},  {256, 128, 12, true},
                              {128, 64, 24, true},   {64, 32, 48, true}};

struct Times {
  std::vector<double> forward, backward;
};

// One forward + backward of layer l in mode m; appends the times.
template <typename Layer>
void run_once(ExecContext& ctx, Layer& layer, typename Layer::Cache& cache, const Tensor& x, Tensor* y,
              Tensor* dy, Tensor* dx, Rng& rng, Times* t, bool record) {
  const double t0 = now_s();
  layer.forward(ctx, x, y, &cache);
  const double t1 = now_s();
  if (dy->shape() != y->shape()) {
    dy->resize(y->shape());
    for (int64_t i = 0; i < dy->size(); ++i) (*dy)[i] = float(rng.uniform(-1, 1));
  }
  layer.backward(ctx, *dy, cache, dx);
  const double t2 = now_s();
  if (record) {
    t->forward.push_back(t1 - t0);
    t->backward.push_back(t2 - t1);
  }
}

void bench(int threads, int rounds, int batch) {
  ThreadPool pool(threads);
  ExecContext ctx(&pool);
  Rng rng(1);
  const ExecContext::ConvBackward modes[2] = {ExecContext::ConvBackward::kPrimitives,
                                              ExecContext::ConvBackward::kGemm};
  double total[2] = {0, 0};
  std::printf("threads %d, batch %d, %d rounds (medians, ms; backward = backward data + weights)\n", threads,
              batch, rounds);
  std::printf("%-7s %-13s %9s %14s %14s %7s  %s\n", "layer", "channels", "forward", "bwd primitive",
              "bwd im2col", "ratio", "auto takes");
  for (const LayerShape& l : kLayers) {
    Tensor x({batch, l.in_channels, l.size, l.size}), y, dy, dx;
    for (int64_t i = 0; i < x.size(); ++i) x[i] = float(rng.uniform(-1, 1));
    Conv2d conv(l.in_channels, l.out_channels, 3, 2, 1, false);
    ConvTranspose2d deconv(l.in_channels, l.out_channels, 3, 2, 1, 1, false);
    Tensor& W = l.transposed ? deconv.W : conv.W;
    for (int64_t i = 0; i < W.size(); ++i) W[i] = float(rng.normal(0, 0.02));
    Conv2d::Cache conv_cache;
    ConvTranspose2d::Cache deconv_cache;
    Times t[2];
    for (int r = 0; r < rounds + 2; ++r)  // two warm-up rounds (kernels generated, buffers grown)
      for (int m = 0; m < 2; ++m) {
        ctx.conv_backward = modes[m];
        if (l.transposed)
          run_once(ctx, deconv, deconv_cache, x, &y, &dy, &dx, rng, &t[m], r >= 2);
        else
          run_once(ctx, conv, conv_cache, x, &y, &dy, &dx, rng, &t[m], r >= 2);
      }
    std::vector<double> fwd = t[0].forward;
    fwd.insert(fwd.end(), t[1].forward.begin(), t[1].forward.end());
    const double f = median(fwd) * 1e3, b0 = median(t[0].backward) * 1e3, b1 = median(t[1].backward) * 1e3;
    total[0] += f + b0;
    total[1] += f + b1;
    ConvPrimitiveShape s;
    s.transposed = l.transposed, s.n = batch, s.in_channels = l.in_channels, s.in_h = s.in_w = l.size;
    s.out_channels = l.out_channels, s.out_h = s.out_w = l.transposed ? 2 * l.size : l.size / 2;
    s.kernel = 3, s.stride = 2, s.pad = 1;
    char ch[32];
    std::snprintf(ch, sizeof ch, "%d->%d", l.in_channels, l.out_channels);
    std::printf("%-7s %-13s %9.1f %14.1f %14.1f %7.2f  %s\n", l.transposed ? "deconv" : "conv", ch, f, b0, b1,
                b1 / b0, conv_primitive_backward_preferred(s) ? "primitives" : "im2col");
  }
  std::printf("all eight, forward + backward: backward on primitives %.1f ms, on im2col %.1f ms, ratio %.2f\n",
              total[0], total[1], total[1] / total[0]);

  Conv2d res(512, 512, 3, 1, 0, false);
  if (!conv2d_uses_our_winograd(ctx, res)) {
    std::printf("residual conv: oneDNN's Winograd on this CPU, ours not used\n\n");
    return;
  }
  for (int64_t i = 0; i < res.W.size(); ++i) res.W[i] = float(rng.normal(0, 0.02));
  Tensor x({batch, 512, 8, 8}), y, dy, dx;
  for (int64_t i = 0; i < x.size(); ++i) x[i] = float(rng.uniform(-1, 1));
  Conv2d::Cache cache;
  Times t[2];
  for (int r = 0; r < rounds + 2; ++r)
    for (int m = 0; m < 2; ++m) {
      ctx.winograd_tile = 2 + m;
      run_once(ctx, res, cache, x, &y, &dy, &dx, rng, &t[m], r >= 2);
    }
  std::printf("%-13s %-13s %9s %14s %7s\n", "residual conv", "tile", "forward", "backward", "f+b");
  for (int m = 0; m < 2; ++m) {
    const double f = median(t[m].forward) * 1e3, b = median(t[m].backward) * 1e3;
    std::printf("%-13s %-13s %9.1f %14.1f %7.1f\n", "512->512 6x6", m ? "F(3x3, 3x3)" : "F(2x2, 3x3)", f, b, f + b);
  }
  const double f2 = median(t[0].forward) + median(t[0].backward), f3 = median(t[1].forward) + median(t[1].backward);
  std::printf("F(3x3, 3x3) / F(2x2, 3x3), forward + backward: %.2f (auto takes F(%dx%d, 3x3))\n\n", f3 / f2,
              winograd_tile_for(6, 6), winograd_tile_for(6, 6));
}

std::vector<int> int_list(const std::string& s) {
  std::vector<int> v;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, ',');) v.push_back(std::atoi(t.c_str()));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> threads{1, 2};
  int rounds = 12, batch = 32;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--threads" && has_value) {
      threads = int_list(argv[++i]);
    } else if (a == "--rounds" && has_value) {
      rounds = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--batch" && has_value) {
      batch = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: bench_conv [--threads 1,2] [--rounds 12] [--batch 32]\n");
      return 2;
    }
  }
  std::printf("oneDNN ISA: %s\n", onednn_cpu_isa());
  for (int t : threads) bench(t, rounds, batch);
  return 0;
}
