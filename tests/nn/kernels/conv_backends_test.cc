// Every convolution backend that this CPU can execute, forced one by one whatever the layers would
// choose here, against the reference in double: forward y, and the backward's dx, dW and db, on
// a few shapes (odd maps, channel counts off the 16-channel blocking, padded and unpadded,
// stride 2, thin outputs, transposed convs). The backends: the reference loops in float, the
// direct loops, im2col + GEMM in fp32 and in bf16 (oneDNN's bf16 kernels where the CPU has them,
// and the emulation everywhere), oneDNN's primitives (direct, with the backward on the primitives
// and on im2col + GEMM, fp32 and bf16; Winograd where oneDNN has it, batch-split and as one
// whole-batch call), and our Winograd F(2x2, 3x3) and F(3x3, 3x3).
//
// The bf16 paths round x, W and dy to bf16 and multiply with fp32 accumulation, so they are held
// to the double reference of the rounded operands (db sums the unrounded dy in fp32).
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "nn/kernels/conv2d_direct.h"
#include "nn/kernels/conv2d_gemm.h"
#include "nn/kernels/conv2d_reference.h"
#include "nn/kernels/conv2d_winograd.h"
#include "nn/kernels/conv_primitive_backend.h"
#include "nn/kernels/conv_transpose2d_gemm.h"
#include "nn/kernels/conv_transpose2d_reference.h"
#include "nn/kernels/gemm.h"
#include "nn/layers/conv2d.h"
#include "nn/layers/conv_transpose2d.h"
#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {

using testing::max_rel_diff;
using testing::random_tensor;
using testing::TensorD;

// One forward and backward of a backend, from zeroed gradients.
struct Result {
  Tensor y, dx, dW, db;
};

struct Problem {
  std::string name;
  bool transposed;
  int cin, cout, k, s, p, op, h, w, n;
  bool bias;
};

// The layer's data: W, b, x, dy in double, and in float (optionally rounded to bf16).
struct Data {
  TensorD W, b, x, dy;
};

float bf16_round(float f) {
  uint16_t h;
  convert_to_bf16(&f, 1, &h);
  const uint32_t u = uint32_t(h) << 16;
  float r;
  std::memcpy(&r, &u, 4);
  return r;
}

TensorD rounded(const TensorD& t) {
  TensorD r(t.shape());
  for (int64_t i = 0; i < t.size(); ++i) r[i] = bf16_round(float(t[i]));
  return r;
}

Shape output_shape(const Problem& q) {
  if (q.transposed) {
    const int oh = (q.h - 1) * q.s - 2 * q.p + q.k + q.op, ow = (q.w - 1) * q.s - 2 * q.p + q.k + q.op;
    return {q.n, q.cout, oh, ow};
  }
  return {q.n, q.cout, (q.h + 2 * q.p - q.k) / q.s + 1, (q.w + 2 * q.p - q.k) / q.s + 1};
}

Shape weight_shape(const Problem& q) {
  return q.transposed ? Shape{q.cin, q.cout, q.k, q.k} : Shape{q.cout, q.cin, q.k, q.k};
}

// The double reference of data d.
Result reference(const Problem& q, const Data& d) {
  const TensorD b = q.bias ? d.b : TensorD();
  const ConvParamsT<double> L{q.cin, q.cout, q.k, q.s, q.p, q.bias, d.W, b};
  TensorD y(output_shape(q)), dx, dW(d.W.shape()), db(b.shape());
  dW.zero();
  db.zero();
  if (q.transposed) {
    conv_transpose2d_reference_forward(L, d.x, &y);
    conv_transpose2d_reference_backward(L, d.x, d.dy, ConvGradsT<double>{dW, db}, &dx);
  } else {
    conv2d_reference_forward(L, d.x, &y);
    conv2d_reference_backward(L, d.x, d.dy, ConvGradsT<double>{dW, db}, &dx);
  }
  return {tensor_cast<float>(y), tensor_cast<float>(dx), tensor_cast<float>(dW), tensor_cast<float>(db)};
}

// Runs a float backend: fwd(L, x, y), then bwd(L, x, dy, G, dx) from zeroed gradients.
using Forward = std::function<void(const ConvParams&, const Tensor&, Tensor*)>;
using Backward = std::function<void(const ConvParams&, const Tensor&, const Tensor&, ConvGrads, Tensor*)>;
Result run_backend(const Problem& q, const Data& d, const Forward& fwd, const Backward& bwd) {
  const Tensor W = tensor_cast<float>(d.W), b = q.bias ? tensor_cast<float>(d.b) : Tensor();
  const Tensor x = tensor_cast<float>(d.x), dy = tensor_cast<float>(d.dy);
  const ConvParams L{q.cin, q.cout, q.k, q.s, q.p, q.bias, W, b};
  Result r;
  r.y.resize(output_shape(q));
  r.dW.resize_zero(W.shape());
  r.db.resize_zero(b.shape());
  fwd(L, x, &r.y);
  bwd(L, x, dy, ConvGrads{r.dW, r.db}, &r.dx);
  return r;
}

void expect_close(const Result& a, const Result& ref, double tol, bool bias, const std::string& what) {
  EXPECT_LT(max_rel_diff(a.y, ref.y), tol) << what << ": y";
  EXPECT_LT(max_rel_diff(a.dx, ref.dx), tol) << what << ": dx";
  EXPECT_LT(max_rel_diff(a.dW, ref.dW), tol) << what << ": dW";
  if (bias) {
    EXPECT_LT(max_rel_diff(a.db, ref.db), tol) << what << ": db";
  }
}

ConvPrimitiveShape primitive_shape(const Problem& q, bool bf16, bool winograd) {
  ConvPrimitiveShape s;
  s.transposed = q.transposed, s.bf16 = bf16, s.winograd = winograd;
  const Shape ys = output_shape(q);
  s.n = q.n, s.in_channels = q.cin, s.in_h = q.h, s.in_w = q.w;
  s.out_channels = q.cout, s.out_h = ys[2], s.out_w = ys[3];
  s.kernel = q.k, s.stride = q.s, s.pad = q.p;
  return s;
}

// Sets every thread's bf16 GEMM emulation on or off.
void force_bf16_emulation(ExecContext& ctx, bool on) {
  for (int t = 0; t < ctx.pool->num_threads(); ++t) ctx.workspace(t).gemm_bf16.force_emulation(on);
}

const std::vector<Problem>& problems() {
  static const std::vector<Problem> p{
      // name, transposed, cin, cout, k, s, p, op, h, w, n, bias
      {"3x3 s1 p1 16->32 7x9", false, 16, 32, 3, 1, 1, 0, 7, 9, 3, true},
      {"3x3 s1 p0 17->24 8x8", false, 17, 24, 3, 1, 0, 0, 8, 8, 5, false},
      {"3x3 s1 p0 32->48 8x8 (residual block map)", false, 32, 48, 3, 1, 0, 0, 8, 8, 4, true},
      {"3x3 s2 p1 16->32 9x9", false, 16, 32, 3, 2, 1, 0, 9, 9, 2, true},
      {"7x7 s1 p0 20->1 14x13 (thin output)", false, 20, 1, 7, 1, 0, 0, 14, 13, 2, true},
      {"5x5 s1 p0 3->5 9x8", false, 3, 5, 5, 1, 0, 0, 9, 8, 3, true},
      {"deconv 3x3 s2 p1 op1 32->16 5x5", true, 32, 16, 3, 2, 1, 1, 5, 5, 3, true},
      {"deconv 4x4 s2 p1 3->2 4x5", true, 3, 2, 4, 2, 1, 0, 4, 5, 2, false},
  };
  return p;
}

TEST(ConvBackendsTest, EveryBackendThisCpuRunsMatchesTheReference) {
  Rng rng(21);
  std::map<std::string, int> ran;  // backend -> problems it ran on
  const bool native_bf16 = bf16_kernels_native();
  for (const int threads : {2, 3}) {
    ThreadPool pool(threads);
    for (const Problem& q : problems()) {
      Data d{random_tensor(weight_shape(q), &rng), random_tensor({q.cout}, &rng),
             random_tensor({q.n, q.cin, q.h, q.w}, &rng), random_tensor(output_shape(q), &rng)};
      const Result ref = reference(q, d);
      const Data d16{rounded(d.W), d.b, rounded(d.x), rounded(d.dy)};
      Result ref16 = reference(q, d16);
      ref16.db = ref.db;  // the bias gradient sums dy in fp32
      const std::string where = q.name + ", " + std::to_string(threads) + " threads";
      auto check = [&](const std::string& backend, bool bf16, const Result& r) {
        expect_close(r, bf16 ? ref16 : ref, 1e-5, q.bias, backend + " on " + where);
        ++ran[backend];
      };
      ExecContext ctx(&pool);
      ExecContext ctx16(&pool);
      ctx16.bf16 = true;

      // The reference loops in float.
      check("reference (float)", false,
            run_backend(q, d, [&](const ConvParams& L, const Tensor& x, Tensor* y) {
              q.transposed ? conv_transpose2d_reference_forward(L, x, y) : conv2d_reference_forward(L, x, y);
            }, [&](const ConvParams& L, const Tensor& x, const Tensor& dy, ConvGrads G, Tensor* dx) {
              q.transposed ? conv_transpose2d_reference_backward(L, x, dy, G, dx)
                           : conv2d_reference_backward(L, x, dy, G, dx);
            }));

      // im2col + GEMM, fp32 and bf16 (emulated; native where oneDNN has the kernels).
      for (const int mode : {0, 1, 2}) {
        if (mode == 2 && !native_bf16) continue;
        ExecContext& c = mode == 0 ? ctx : ctx16;
        force_bf16_emulation(ctx16, mode == 1);
        ConvGemmState state;
        const std::string name = mode == 0 ? "gemm fp32" : mode == 1 ? "gemm bf16 emulated" : "gemm bf16 native";
        check(name, mode > 0,
              run_backend(q, d, [&](const ConvParams& L, const Tensor& x, Tensor* y) {
                q.transposed ? conv_transpose2d_gemm_forward(c, L, x, y, &state) : conv2d_gemm_forward(c, L, x, y, &state);
              }, [&](const ConvParams& L, const Tensor& x, const Tensor& dy, ConvGrads G, Tensor* dx) {
                q.transposed ? conv_transpose2d_gemm_backward(c, L, x, dy, &state, G, dx)
                             : conv2d_gemm_backward(c, L, x, dy, &state, G, dx);
              }));
      }
      force_bf16_emulation(ctx16, false);

      if (!q.transposed) {
        // The direct loops: any channel counts, stride 1, no padding.
        if (conv2d_direct_available() && q.s == 1 && q.p == 0) {
          check("direct", false,
                run_backend(q, d, [&](const ConvParams& L, const Tensor& x, Tensor* y) { conv2d_direct_forward(ctx, L, x, y); },
                    [&](const ConvParams& L, const Tensor& x, const Tensor& dy, ConvGrads G, Tensor* dx) {
                      conv2d_direct_backward(ctx, L, x, dy, G, dx);
                    }));
        }
        // Our Winograd, both tiles, whatever oneDNN has.
        if (q.k == 3 && q.s == 1) {
          for (const int tile : {2, 3}) {
            ConvWinogradState state;
            check("our Winograd F(" + std::to_string(tile) + "x" + std::to_string(tile) + ", 3x3)", false,
                  run_backend(q, d, [&](const ConvParams& L, const Tensor& x, Tensor* y) {
                    conv2d_winograd_forward(ctx, L, x, y, tile, &state);
                  }, [&](const ConvParams& L, const Tensor& x, const Tensor& dy, ConvGrads G, Tensor* dx) {
                    conv2d_winograd_backward(ctx, L, x, dy, state, G, dx);
                  }));
            EXPECT_EQ(state.tile, tile);
          }
        }
      }

      // oneDNN's primitives: fp32 (backward on the primitives and on GEMM), bf16, and Winograd.
      for (const int mode : {0, 1, 2}) {  // 0 fp32 direct, 1 bf16, 2 fp32 Winograd asked for
        const ConvPrimitiveShape s = primitive_shape(q, mode == 1, mode == 2);
        ExecContext& c = mode == 1 ? ctx16 : ctx;
        if (!conv_primitive_usable(c.workspace(0).conv_primitives, s, threads)) continue;
        const bool wino = mode == 2 && conv_primitive_is_winograd(c.workspace(0).conv_primitives, s);
        if (mode == 2 && !wino) continue;  // oneDNN has no Winograd kernel for it here (see below)
        for (const auto cb : {ExecContext::ConvBackward::kPrimitives, ExecContext::ConvBackward::kGemm}) {
          c.conv_backward = cb;
          c.winograd = mode == 2;
          ConvPrimitiveWeights w;
          ConvGemmState none;
          const std::string name = std::string(mode == 2 ? "oneDNN Winograd" : "oneDNN primitives") +
                                   (mode == 1 ? " bf16" : " fp32") +
                                   (cb == ExecContext::ConvBackward::kGemm ? ", backward on GEMM" : "");
          check(name, mode == 1,
                run_backend(q, d, [&](const ConvParams& L, const Tensor& x, Tensor* y) {
                  conv_primitive_layer_forward(c, L, s, x, y, &w);
                }, [&](const ConvParams& L, const Tensor& x, const Tensor& dy, ConvGrads G, Tensor* dx) {
                  if (cb == ExecContext::ConvBackward::kPrimitives)
                    conv_primitive_layer_backward(c, L, s, x, dy, w, G, dx);
                  else if (q.transposed)
                    conv_transpose2d_gemm_backward(c, L, x, dy, nullptr, G, dx);
                  else
                    conv2d_gemm_backward(c, L, x, dy, nullptr, G, dx);
                }));
          ConvPrimitiveShape whole;
          if (mode == 2 && cb == ExecContext::ConvBackward::kPrimitives && whole_batch_call(c, s, &whole)) ++ran["oneDNN Winograd, whole-batch call"];
        }
        ctx.conv_backward = ctx16.conv_backward = ExecContext::ConvBackward::kAuto;
        ctx.winograd = true;
      }
    }
  }

  // Each backend this CPU can run ran on some problem.
  std::vector<std::string> expected{"reference (float)", "gemm fp32", "gemm bf16 emulated",
                                    "our Winograd F(2x2, 3x3)", "our Winograd F(3x3, 3x3)",
                                    "oneDNN primitives fp32", "oneDNN primitives fp32, backward on GEMM",
                                    "oneDNN primitives bf16", "oneDNN primitives bf16, backward on GEMM"};
  if (native_bf16) expected.push_back("gemm bf16 native");
  if (conv2d_direct_available()) expected.push_back("direct");
  if (conv_winograd_available()) {
    expected.push_back("oneDNN Winograd fp32");
    expected.push_back("oneDNN Winograd fp32, backward on GEMM");
    expected.push_back("oneDNN Winograd, whole-batch call");
  }
  for (const std::string& b : expected) EXPECT_GT(ran[b], 0) << b << " never ran";
  std::string list;
  for (const auto& [b, count] : ran) list += "  " + b + ": " + std::to_string(count) + "\n";
  std::printf("note: oneDNN ISA %s; backends checked (problem runs):\n%s", onednn_cpu_isa(), list.c_str());
}

// What this CPU has, stated so that a wrong detection fails instead of quietly dropping a backend
// from the test above: oneDNN 2.6 has Winograd and bf16 matmul kernels on AVX-512 only (on AVX2
// CPUs such as Zen 3, asking for Winograd gives the direct kernels, and bf16 is emulated).
TEST(ConvBackendsTest, AvailabilityFollowsTheIsa) {
  const bool avx512 = std::strncmp(onednn_cpu_isa(), "avx512", 6) == 0;
  EXPECT_EQ(conv_winograd_available(), avx512) << onednn_cpu_isa();
  EXPECT_EQ(bf16_kernels_native(), avx512) << onednn_cpu_isa();
#if defined(__AVX2__) && defined(__FMA__)
  EXPECT_TRUE(conv2d_direct_available()) << "the direct loops are built for AVX2 + FMA and up";
#endif
  if (!avx512) {
    // The Winograd shape then runs on the direct primitives, and gives the same result.
    Problem q{"", false, 32, 48, 3, 1, 0, 0, 8, 8, 4, true};
    EXPECT_FALSE(conv_primitive_is_winograd(primitive_shape(q, false, true)));
    EXPECT_TRUE(conv_primitive_supported(primitive_shape(q, false, true)));
  }
}

// The layers record the backend their forward ran on, and hold that backend's state only.
TEST(ConvBackendsTest, LayerCacheHoldsTheChosenBackendsState) {
  ThreadPool pool(2);
  ExecContext ctx(&pool), ref(&pool);
  ref.fast = false;
  Rng rng(22);
  Conv2d thin(20, 1, 7, 1, 0, true), wide(16, 32, 3, 2, 1, true);
  ConvTranspose2d up(32, 16, 3, 2, 1, 1, true);
  Tensor y, xt = tensor_cast<float>(random_tensor({2, 20, 14, 14}, &rng));
  Tensor xw = tensor_cast<float>(random_tensor({2, 16, 9, 9}, &rng));
  Tensor xu = tensor_cast<float>(random_tensor({2, 32, 5, 5}, &rng));
  Conv2d::Cache c;
  ConvTranspose2d::Cache cu;
  thin.forward(ref, xt, &y, &c);
  EXPECT_EQ(c.backend, ConvBackend::kReference);
  EXPECT_TRUE(std::holds_alternative<std::monostate>(c.state));
  if (conv2d_direct_available()) {
    thin.forward(ctx, xt, &y, &c);
    EXPECT_EQ(c.backend, ConvBackend::kDirect);
    EXPECT_TRUE(std::holds_alternative<std::monostate>(c.state));
  }
  ExecContext bf16(&pool);
  bf16.bf16 = true;
  Conv2d stem(1, 8, 7, 1, 3, false);
  Tensor xs = tensor_cast<float>(random_tensor({2, 1, 12, 12}, &rng));
  stem.forward(bf16, xs, &y, &c);
  EXPECT_EQ(c.backend, ConvBackend::kGemm);
  ASSERT_TRUE(std::holds_alternative<ConvGemmState>(c.state));
  EXPECT_TRUE(std::get<ConvGemmState>(c.state).has_bf16);
  wide.forward(ctx, xw, &y, &c);
  EXPECT_EQ(c.backend, ConvBackend::kPrimitives);
  EXPECT_TRUE(std::holds_alternative<ConvPrimitiveWeights>(c.state));
  up.forward(ctx, xu, &y, &cu);
  EXPECT_EQ(cu.backend, ConvBackend::kPrimitives);
  EXPECT_TRUE(std::holds_alternative<ConvPrimitiveWeights>(cu.state));
  up.forward(ref, xu, &y, &cu);
  EXPECT_EQ(cu.backend, ConvBackend::kReference);
  EXPECT_TRUE(std::holds_alternative<std::monostate>(cu.state));
}

}  // namespace
}  // namespace transteleop
