#include "runtime/engine.h"

#include <chrono>
#include <cstring>
#include <vector>

#include "core/error.h"
#include "core/large_page_buffer.h"
#include "core/thread_pool.h"
#include "nn/exec_context.h"
#include "nn/kernels/conv2d_direct.h"
#include "nn/kernels/gemm.h"
#include "nn/kernels/winograd_frozen.h"
#include "nn/layers/affine_grid.h"
#include "nn/layers/conv2d.h"
#include "nn/layers/grid_sample.h"
#include "nn/layers/max_pool2d.h"
#include "nn/layers/reflection_pad2d.h"
#include "nn/layers/tensor_ops.h"
#include "runtime/bf16.h"
#include "runtime/gemv.h"

namespace transteleop {

bool cpu_has_native_bf16() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512bf16") || __builtin_cpu_supports("amx-bf16");
}

namespace {

// Rounds x to bf16 in place, split over the pool.
void round_to_bf16(ExecContext& ctx, Tensor* x, std::vector<uint16_t>* bits) {
  if (bits->size() < size_t(x->size())) bits->resize(size_t(x->size()));
  ctx.pool->parallel_for(x->size(), [&](int64_t b, int64_t e, int) {
    round_to_bf16_in_place(x->data() + b, e - b, bits->data() + b);
  }, 1 << 14);
}

}  // namespace

struct InferenceEngine::Impl {
  // One folded layer ready to run: a conv on nn's Conv2d (its backend chosen as in training), or a
  // linear layer on the GEMM kernels with the bf16 weights converted once.
  struct Layer {
    const FoldedLayer* spec = nullptr;
    std::unique_ptr<Conv2d> conv;
    Conv2d::Cache conv_cache;
    ReflectionPad2d pad{0};
    ReflectionPad2d::Cache pad_cache;
    Tensor padded, out;
    // A linear layer's weights, moved out of the model onto large pages: fp32, or bf16 for a
    // bf16 model.
    LargePageBuffer<float> weight_f32;
    LargePageBuffer<uint16_t> weight_bf16;
    // On nn's direct loops instead of Conv2d's choice (im2col + sgemm, which allocates per call).
    bool thin = false;
    // A 3x3 stride-1 conv (the residual blocks') may run on FrozenWinograd3x3, made in the
    // warm-up frame when the input's size is known.
    bool winograd_candidate = false;
    std::unique_ptr<FrozenWinograd3x3> winograd;
    double total_ns = 0;  // EngineOptions::profile
  };

  Impl(InferenceModel m, const EngineOptions& o)
      : model(std::move(m)),
        pool(o.threads < 1 ? 1 : o.threads),
        ctx(&pool),
        grid_maker(model.net.image_size, model.net.image_size) {
    if (o.threads < 1 || o.threads > 256)
      throw Error(str("inference engine: threads = ", o.threads, ", expected 1..256"));
    bf16 = model.precision == ModelPrecision::kBf16;
    emulate = bf16 && (o.force_bf16_emulation || !cpu_has_native_bf16());
    forced = o.force_bf16_emulation;
    profile = o.profile;
    ctx.training = false;
    ctx.frozen_weights = true;
    // nn's Winograd layers (which transform the weights in every call) lose to oneDNN's direct
    // primitives at batch 1; the residual convs take FrozenWinograd3x3 instead (options.winograd).
    ctx.winograd = false;
    ctx.fast = true;
    ctx.bf16 = bf16 && !emulate;
    const std::vector<FoldedLayer> want = expected_layers(model.net);
    if (want.size() != model.layers.size())
      throw Error(str("inference engine: the model has ", model.layers.size(), " layers, its structure ",
                      want.size()));
    for (size_t i = 0; i < want.size(); ++i) {
      const FoldedLayer& spec = model.layers[i];
      if (spec.name != want[i].name || spec.kind != want[i].kind || spec.in != want[i].in ||
          spec.out != want[i].out)
        throw Error(str("inference engine: layer ", i, " is '", spec.name, "', the structure needs '",
                        want[i].name, "'"));
      Layer L;
      L.spec = &spec;
      if (spec.kind == FoldedLayer::Kind::kConv) {
        L.conv = std::make_unique<Conv2d>(spec.in, spec.out, spec.kernel, spec.stride, spec.pad, true);
        L.conv->W.copy_from(spec.weight);
        L.conv->b.copy_from(spec.bias);
        model.layers[i].weight = Tensor();  // the conv holds its own copy
        L.pad = ReflectionPad2d(spec.reflect_pad);
        L.thin = (spec.in < 16 || spec.out < 16) && conv2d_direct_supports(L.conv->args());
        L.winograd_candidate = o.winograd && spec.kernel == 3 && spec.stride == 1 && spec.pad == 0;
      } else {
        FoldedLayer& owned = model.layers[i];
        const size_t n = size_t(owned.weight.size());
        if (bf16) {
          L.weight_bf16 = LargePageBuffer<uint16_t>(n);
          convert_to_bf16(owned.weight.data(), int64_t(n), L.weight_bf16.data());
        } else {
          L.weight_f32 = LargePageBuffer<float>(n);
          std::memcpy(L.weight_f32.data(), owned.weight.data(), n * sizeof(float));
        }
        owned.weight = Tensor();  // the engine's copy is the only one kept
      }
      layers.push_back(std::move(L));
    }
    const int S = model.net.image_size;
    input.resize({1, 1, S, S});
    input.zero();
    std::vector<float> warm(size_t(model.joints()));
    run(input.data(), warm.data());  // builds every primitive and buffer
  }

  Layer& next() { return layers[cursor++]; }

  using Clock = std::chrono::steady_clock;

  // Adds the time since t0 to `ns` when profiling.
  void lap(Clock::time_point t0, double* ns) const {
    if (profile && counting) *ns += double(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count());
  }

  // The next layer through `impl`, its time added to the layer's when profiling.
  const Tensor& timed(const Tensor& (Impl::*impl)(const Tensor&), const Tensor& x) {
    const auto t0 = Clock::now();
    Layer& L = layers[cursor];
    const Tensor& y = (this->*impl)(x);
    lap(t0, &L.total_ns);
    return y;
  }
  const Tensor& conv(const Tensor& x) { return timed(&Impl::conv_impl, x); }
  const Tensor& linear(const Tensor& x) { return timed(&Impl::linear_impl, x); }

  // y = act(conv(reflect_pad(x)))
  const Tensor& conv_impl(const Tensor& x) {
    Layer& L = next();
    if (L.winograd_candidate && !L.winograd) {
      const int H = x.dim(2), W = x.dim(3);
      if (FrozenWinograd3x3::supports(L.spec->in, L.spec->out, H, W, L.spec->reflect_pad))
        L.winograd = std::make_unique<FrozenWinograd3x3>(
            L.conv->W, L.conv->b, H, W, L.spec->reflect_pad,
            !bf16 ? FrozenWinograd3x3::Precision::kF32
            : emulate ? FrozenWinograd3x3::Precision::kBf16Emulated
                      : FrozenWinograd3x3::Precision::kBf16Native);
      L.winograd_candidate = false;
    }
    if (L.winograd) {
      L.out.resize({1, L.spec->out, L.winograd->out_h(), L.winograd->out_w()});
      L.winograd->forward(ctx.pool, x.data(), L.out.data());
      activation_forward(ctx, L.spec->act, &L.out);
      return L.out;
    }
    const Tensor* in = &x;
    if (L.spec->reflect_pad > 0) {
      L.pad.forward(ctx, x, &L.padded, &L.pad_cache);
      in = &L.padded;
    }
    if (emulate || (bf16 && L.thin)) {
      if (in != &L.padded) {
        L.padded.copy_from(x);
        in = &L.padded;
      }
      round_to_bf16(ctx, &L.padded, &bits);
    }
    if (L.thin) {
      L.out.resize(L.conv->output_shape(in->shape()));
      conv2d_direct_forward(ctx, L.conv->args(), *in, &L.out);
    } else {
      L.conv->forward(ctx, *in, &L.out, &L.conv_cache);
    }
    activation_forward(ctx, L.spec->act, &L.out);
    return L.out;
  }

  // y = act(x W^T + b), x (1, in), on the engine's matrix-vector kernels (runtime/gemv.h).
  const Tensor& linear_impl(const Tensor& x) {
    Layer& L = next();
    const FoldedLayer& s = *L.spec;
    TT_CHECK(x.size() == s.in, "engine: ", s.name, " input ", x.shape());
    L.out.resize({1, s.out});
    const float* xd = x.data();
    if (bf16 && emulate) {
      L.padded.copy_from(x);
      round_to_bf16(ctx, &L.padded, &bits);
      xd = L.padded.data();
    } else if (bf16) {
      if (x_bf16.size() < size_t(s.in)) x_bf16.resize(size_t(s.in));
      convert_to_bf16(x.data(), s.in, x_bf16.data());
    }
    float* y = L.out.data();
    const float* w32 = L.weight_f32.data();
    const uint16_t* w16 = L.weight_bf16.data();
    ctx.pool->parallel_for(s.out, [&](int64_t o0, int64_t o1, int) {
      if (!bf16)
        gemv_f32(w32, xd, s.bias.data(), s.in, o0, o1, y);
      else if (emulate)
        gemv_bf16_emulated(w16, xd, s.bias.data(), s.in, o0, o1, y);
      else
        gemv_bf16_native(w16, x_bf16.data(), s.bias.data(), s.in, o0, o1, y);
    }, 8);
    activation_forward(ctx, s.act, &L.out);
    return L.out;
  }

  void run(const float* image, float* joints_rad) {
    const int S = model.net.image_size;
    if (image != input.data()) std::memcpy(input.data(), image, sizeof(float) * size_t(S) * S);
    cursor = 0;
    const Tensor* x = &input;
    if (model.net.use_stn) {
      conv(input);  // loc1
      auto t0 = Clock::now();
      pool2.forward(ctx, layers[0].out, &p1, &pool_cache1);
      activation_forward(ctx, Activation::kReLU, &p1);
      lap(t0, &other_ns[kPoolNs]);
      conv(p1);  // loc2
      t0 = Clock::now();
      pool2.forward(ctx, layers[1].out, &p2, &pool_cache2);
      activation_forward(ctx, Activation::kReLU, &p2);
      flatten_forward(p2, &flat);
      lap(t0, &other_ns[kPoolNs]);
      const Tensor& h1 = linear(flat);
      const Tensor& h2 = linear(h1);
      const Tensor& theta = linear(h2);
      t0 = Clock::now();
      grid_maker.forward(ctx, theta, &grid);
      sampler.forward(ctx, input, grid, &warped, &sampler_cache);
      lap(t0, &other_ns[kSampleNs]);
      x = &warped;
    }
    const int downs = 5;  // stem + 4 stride-2 convs
    for (int i = 0; i < downs; ++i) x = &conv(*x);
    for (int r = 0; r < model.net.residual_blocks; ++r) {
      const Tensor& h = conv(*x);
      const Tensor& b = conv(h);
      Tensor& sum = res_out[r % 2];
      const auto t0 = Clock::now();
      add_forward(ctx, *x, b, &sum);
      lap(t0, &other_ns[kAddNs]);
      x = &sum;
    }
    flatten_forward(*x, &flat2);
    const Tensor* z = &flat2;
    while (cursor < layers.size()) z = &linear(*z);
    std::memcpy(joints_rad, z->data(), sizeof(float) * size_t(model.joints()));
    if (counting) ++frames;
    counting = true;  // the warm-up frame in the constructor is not counted
  }

  std::string kernel_of(const Layer& L) const {
    const std::string prec = !bf16 ? "fp32" : emulate ? "bf16 emulated" : "bf16 native";
    if (L.spec->kind != FoldedLayer::Kind::kConv) return "gemv " + prec;
    if (L.winograd) return "Winograd F(2x2,3x3) " + prec;
    if (L.thin) return std::string("direct loops ") + (bf16 ? "bf16 emulated" : "fp32");
    return "oneDNN " + (emulate ? std::string("fp32 on bf16-rounded inputs") : prec);
  }

  enum { kPoolNs, kSampleNs, kAddNs, kOtherCount };
  double other_ns[kOtherCount] = {};
  bool profile = false, counting = false;
  int64_t frames = 0;

  InferenceModel model;
  ThreadPool pool;
  ExecContext ctx;
  bool bf16 = false, emulate = false, forced = false;
  std::vector<Layer> layers;
  size_t cursor = 0;
  Tensor input, p1, p2, flat, grid, warped, flat2;
  Tensor res_out[2];
  std::vector<uint16_t> bits, x_bf16;
  MaxPool2d pool2{2, 2};
  MaxPool2d::Cache pool_cache1, pool_cache2;
  AffineGrid grid_maker{1, 1};
  GridSample sampler;
  GridSample::Cache sampler_cache;
};

InferenceEngine::InferenceEngine(InferenceModel model, const EngineOptions& options) {
  impl_ = std::make_unique<Impl>(std::move(model), options);
}

InferenceEngine::~InferenceEngine() = default;

void InferenceEngine::run(const float* input, float* joints_rad) { impl_->run(input, joints_rad); }
const InferenceModel& InferenceEngine::model() const { return impl_->model; }
bool InferenceEngine::bf16_emulated() const { return impl_->emulate; }
int InferenceEngine::threads() const { return impl_->pool.num_threads(); }
std::vector<LayerTiming> InferenceEngine::layer_timings() const {
  const Impl& m = *impl_;
  std::vector<LayerTiming> out;
  if (!m.profile || m.frames == 0) return out;
  const double per = 1e-6 / double(m.frames);
  const auto add = [&](std::string name, std::string kernel, double ns) {
    out.push_back({std::move(name), std::move(kernel), ns * per});
  };
  for (size_t i = 0; i < m.layers.size(); ++i) {
    const Impl::Layer& L = m.layers[i];
    add(L.spec->name, m.kernel_of(L), L.total_ns);
    if (L.spec->name == "stn.loc2") add("stn.pool+relu", "nn", m.other_ns[Impl::kPoolNs]);
    if (L.spec->name == "stn.fc3") add("stn.grid+sample", "nn", m.other_ns[Impl::kSampleNs]);
  }
  if (m.model.net.residual_blocks > 0) add("residual adds", "nn", m.other_ns[Impl::kAddNs]);
  return out;
}

int InferenceEngine::winograd_layers() const {
  int n = 0;
  for (const Impl::Layer& L : impl_->layers) n += L.winograd != nullptr;
  return n;
}
const Tensor* InferenceEngine::warped_input() const {
  return impl_->model.net.use_stn ? &impl_->warped : nullptr;
}

std::string InferenceEngine::precision_description() const {
  if (!impl_->bf16) return "fp32";
  if (!impl_->emulate) return "bf16 (native: AVX512-BF16 dot products)";
  return impl_->forced ? "bf16 (emulated in fp32: forced)"
                       : "bf16 (emulated in fp32: this CPU has no AVX512-BF16 or AMX)";
}

}  // namespace transteleop
