// Convolution through oneDNN primitives (see conv_primitive.h). Per workspace: a cache from
// shape to the three primitives, the reorders between our plain NCHW/OIHW tensors and the layouts
// the primitives chose (format_tag::any), memory objects whose data handles are set per call, and
// grow-only buffers for the blocked activations and the user-managed scratchpad. Execution goes
// through the C API with an argument array on the stack (the C++ wrapper builds a map per call).
#include "nn/kernels/conv_primitive.h"

#include <cstring>
#include <map>
#include <memory>
#include <tuple>

#include <dnnl.hpp>

#include "core/error.h"

extern "C" void omp_set_num_threads(int);  // libgomp, which libdnnl is built against

namespace transteleop {

namespace {

using dt = dnnl::memory::data_type;
using tag = dnnl::memory::format_tag;
using dnnl::memory;

// Batch size whose forward/backward-data primitives fix a layer's weight layouts; the primitives
// of every other chunk size are created with exactly these layouts, so one reordered copy of the
// weights serves all threads.
constexpr int kCanonicalBatch = 16;

using Key = std::tuple<bool, bool, bool, int, int, int, int, int, int, int, int, int, int, int>;
Key key_of(const ConvPrimitiveShape& s) {
  return {s.transposed, s.bf16, s.winograd, s.omp_threads, s.n, s.in_channels, s.in_h, s.in_w, s.out_channels, s.out_h, s.out_w,
          s.kernel, s.stride, s.pad};
}

// A reorder between a plain and a primitive layout; identity when the layouts are equal.
struct Reorder {
  bool identity = true;
  dnnl::primitive prim;
  memory src, dst;
  memory::desc scratch;
};

// One primitive with memory objects for its arguments.
struct Prim {
  dnnl::primitive prim;
  memory::desc scratch;
};

struct Entry {
  bool ok = false;
  bool winograd = false;  // the primitives are oneDNN's Winograd ones
  memory::desc x_plain, y_plain, w_plain;          // f32 plain layouts of x, y, W
  memory::desc f_src, f_w, f_dst;                  // forward
  memory::desc d_dsrc, d_w, d_ddst;                // backward data
  memory::desc w_src, w_dw, w_ddst;                // backward weights
  Prim fwd, bwd_data, bwd_weights;
  Reorder x_to_f, f_dst_to_y, dy_to_d, d_dsrc_to_dx, x_to_w, dy_to_w, dw_to_plain;
  Reorder w_to_f, w_to_d;
  // Memory objects of the primitives' arguments (handles set per call).
  memory m_f_src, m_f_w, m_f_dst, m_d_dsrc, m_d_w, m_d_ddst, m_w_src, m_w_dw, m_w_ddst, m_scratch;
};

// The weight layouts of a layer geometry: those of its primitives at kCanonicalBatch, and whether
// they are the Winograd ones (see canonical_weights).
struct Canonical {
  memory::desc fw, dw;
  bool winograd = false;
};

}  // namespace

struct ConvPrimitiveWorkspace::State {
  dnnl::engine engine{dnnl::engine::kind::cpu, 0};
  dnnl::stream stream{engine};
  std::map<Key, std::unique_ptr<Entry>> cache;
  std::map<Key, Canonical> canon;  // by the shape at kCanonicalBatch
  AlignedBytes act_a, act_b, act_c, dw, scratchpad;
};

namespace {

using ThreadState = ConvPrimitiveWorkspace::State;

// The calling thread's OpenMP team size for one call: oneDNN primitives must run with the thread
// count they were created with, so creation and execution both happen inside this scope; back
// to one thread (the batch-split default: our pool splits the batch, one OpenMP thread each)
// after it.
class OmpTeam {
 public:
  explicit OmpTeam(int threads) : threads_(threads) { omp_set_num_threads(threads_); }
  ~OmpTeam() {
    if (threads_ > 1) omp_set_num_threads(1);
  }
  OmpTeam(const OmpTeam&) = delete;
  OmpTeam& operator=(const OmpTeam&) = delete;

 private:
  int threads_;
};

dnnl::primitive_attr user_scratchpad() {
  dnnl::primitive_attr a;
  a.set_scratchpad_mode(dnnl::scratchpad_mode::user);
  return a;
}

Reorder make_reorder(ThreadState& st, const memory::desc& from, const memory::desc& to) {
  Reorder r;
  if (from == to) return r;
  r.identity = false;
  dnnl::reorder::primitive_desc pd(st.engine, from, st.engine, to, user_scratchpad());
  r.prim = dnnl::reorder(pd);
  r.scratch = pd.scratchpad_desc();
  r.src = memory(from, st.engine, DNNL_MEMORY_NONE);
  r.dst = memory(to, st.engine, DNNL_MEMORY_NONE);
  return r;
}

void check(dnnl_status_t st, const char* what) {
  TT_CHECK(st == dnnl_success, "oneDNN ", what, " failed with status ", static_cast<int>(st));
}

// Executes prim with args (arg id, memory, data pointer); sets the handles first.
void run(ThreadState& st, const Prim& p, std::initializer_list<std::tuple<int, memory*, const void*>> args,
         const char* what) {
  dnnl_exec_arg_t a[8];
  int n = 0;
  for (const auto& [id, mem, ptr] : args) {
    mem->set_data_handle(const_cast<void*>(ptr));
    a[n++] = {id, mem->get()};
  }
  (void)st;
  check(dnnl_primitive_execute(p.prim.get(), st.stream.get(), n, a), what);
}

// Runs the reorder from -> to; returns `to`, or `from` when the reorder is the identity.
const void* reorder(ThreadState& st, Reorder& r, memory& scratch_mem, const void* from, void* to) {
  if (r.identity) return from;
  r.src.set_data_handle(const_cast<void*>(from));
  r.dst.set_data_handle(to);
  dnnl_exec_arg_t a[3] = {{DNNL_ARG_FROM, r.src.get()}, {DNNL_ARG_TO, r.dst.get()},
                          {DNNL_ARG_SCRATCHPAD, scratch_mem.get()}};
  check(dnnl_primitive_execute(r.prim.get(), st.stream.get(), r.scratch.get_size() ? 3 : 2, a), "reorder");
  return to;
}

memory::dims dims_x(const ConvPrimitiveShape& s) { return {s.n, s.in_channels, s.in_h, s.in_w}; }
memory::dims dims_y(const ConvPrimitiveShape& s) { return {s.n, s.out_channels, s.out_h, s.out_w}; }
// oneDNN's logical weight dims are (out, in, k, k) for both kinds; a transposed conv's plain
// PyTorch layout (in, out, k, k) is then the `iohw` tag.
memory::dims dims_w(const ConvPrimitiveShape& s) { return {s.out_channels, s.in_channels, s.kernel, s.kernel}; }

// The forward/backward-data/backward-weights primitive descriptors of shape s; weight layouts
// `any`, or fixed to fw / dw when given.
struct Pds {
  dnnl::primitive_desc fwd, bwd_data, bwd_weights;
};

Pds make_pds(ThreadState& st, const ConvPrimitiveShape& s, const memory::desc* fw, const memory::desc* dw,
             bool winograd = false) {
  const dt in = s.bf16 ? dt::bf16 : dt::f32;
  const memory::desc src(dims_x(s), in, tag::any), dst(dims_y(s), dt::f32, tag::any),
      dst_in(dims_y(s), in, tag::any), dsrc(dims_x(s), dt::f32, tag::any),
      w_any(dims_w(s), in, tag::any), dw_any(dims_w(s), dt::f32, tag::any);
  const memory::dims strides{s.stride, s.stride}, pl{s.pad, s.pad};
  // Bottom/right padding: the conv relation in = (out - 1) s + k - pl - pr, with in/out swapped
  // for a transposed conv (whose x is the conv's output).
  const int ih = s.transposed ? s.out_h : s.in_h, iw = s.transposed ? s.out_w : s.in_w;
  const int oh = s.transposed ? s.in_h : s.out_h, ow = s.transposed ? s.in_w : s.out_w;
  const memory::dims pr{(oh - 1) * s.stride + s.kernel - ih - s.pad, (ow - 1) * s.stride + s.kernel - iw - s.pad};
  const memory::desc& wf = fw ? *fw : w_any;
  const memory::desc& wd = dw ? *dw : w_any;
  const auto attr = user_scratchpad();
  Pds p;
  if (!s.transposed) {
    using namespace dnnl;
    const algorithm alg = winograd ? algorithm::convolution_winograd : algorithm::convolution_direct;
    convolution_forward::primitive_desc f(
        convolution_forward::desc(prop_kind::forward_training, alg, src, wf, dst, strides, pl, pr), attr,
        st.engine);
    convolution_backward_data::primitive_desc d(
        convolution_backward_data::desc(alg, dsrc, wd, dst_in, strides, pl, pr), attr, st.engine, f);
    convolution_backward_weights::primitive_desc w(
        convolution_backward_weights::desc(alg, src, dw_any, dst_in, strides, pl, pr), attr, st.engine, f);
    p = {f, d, w};
  } else {
    using namespace dnnl;
    deconvolution_forward::primitive_desc f(
        deconvolution_forward::desc(prop_kind::forward_training, algorithm::deconvolution_direct, src, wf, dst,
                                    strides, pl, pr),
        attr, st.engine);
    deconvolution_backward_data::primitive_desc d(
        deconvolution_backward_data::desc(algorithm::deconvolution_direct, dsrc, wd, dst_in, strides, pl, pr),
        attr, st.engine, f);
    deconvolution_backward_weights::primitive_desc w(
        deconvolution_backward_weights::desc(algorithm::deconvolution_direct, src, dw_any, dst_in, strides, pl,
                                             pr),
        attr, st.engine, f);
    p = {f, d, w};
  }
  return p;
}

memory::desc weights_desc(const dnnl::primitive_desc& pd) { return pd.query_md(dnnl::query::weights_md, 0); }

bool winograd_eligible(const ConvPrimitiveShape& s) {
  return s.winograd && !s.transposed && !s.bf16 && s.kernel == 3 && s.stride == 1;
}

// The weight layouts of a layer geometry: those of its primitives at kCanonicalBatch, and whether
// they are the Winograd ones (asked for and available; their backward-data weight layout differs
// from the direct one's, so the choice is made once per geometry, here).
bool canonical_weights(ThreadState& st, ConvPrimitiveShape s, Canonical* out) {
  s.n = kCanonicalBatch;
  s.omp_threads = 1;  // layouts do not depend on the team
  std::map<Key, Canonical>& canon = st.canon;
  auto it = canon.find(key_of(s));
  if (it == canon.end()) {
    Canonical c;  // zero descs: unsupported
    for (const bool wino : {true, false}) {
      if (wino && !winograd_eligible(s)) continue;
      try {
        Pds p = make_pds(st, s, nullptr, nullptr, wino);
        c = {weights_desc(p.fwd), weights_desc(p.bwd_data), wino};
        break;
      } catch (const dnnl::error&) {
      }
    }
    it = canon.emplace(key_of(s), c).first;
  }
  *out = it->second;
  return out->fw.get_size() > 0;
}

Entry& entry(ThreadState& st, const ConvPrimitiveShape& s) {
  auto& slot = st.cache[key_of(s)];
  if (slot) return *slot;
  slot = std::make_unique<Entry>();
  Entry& e = *slot;
  Canonical canon;
  if (!canonical_weights(st, s, &canon)) return e;
  Pds p;
  try {
    p = make_pds(st, s, &canon.fw, &canon.dw, canon.winograd);
  } catch (const dnnl::error&) {
    return e;  // e.ok stays false: the caller takes the GEMM path
  }
  e.winograd = canon.winograd;
  e.x_plain = memory::desc(dims_x(s), dt::f32, tag::nchw);
  e.y_plain = memory::desc(dims_y(s), dt::f32, tag::nchw);
  e.w_plain = memory::desc(dims_w(s), dt::f32, s.transposed ? tag::iohw : tag::oihw);
  e.f_src = p.fwd.src_desc(), e.f_w = weights_desc(p.fwd), e.f_dst = p.fwd.dst_desc();
  e.d_dsrc = p.bwd_data.diff_src_desc(), e.d_w = weights_desc(p.bwd_data), e.d_ddst = p.bwd_data.diff_dst_desc();
  e.w_src = p.bwd_weights.src_desc(), e.w_dw = p.bwd_weights.diff_weights_desc(),
  e.w_ddst = p.bwd_weights.diff_dst_desc();
  e.fwd = {dnnl::primitive(p.fwd), p.fwd.scratchpad_desc()};
  e.bwd_data = {dnnl::primitive(p.bwd_data), p.bwd_data.scratchpad_desc()};
  e.bwd_weights = {dnnl::primitive(p.bwd_weights), p.bwd_weights.scratchpad_desc()};
  e.x_to_f = make_reorder(st, e.x_plain, e.f_src);
  e.f_dst_to_y = make_reorder(st, e.f_dst, e.y_plain);
  e.dy_to_d = make_reorder(st, e.y_plain, e.d_ddst);
  e.d_dsrc_to_dx = make_reorder(st, e.d_dsrc, e.x_plain);
  e.x_to_w = make_reorder(st, e.x_plain, e.w_src);
  e.dy_to_w = make_reorder(st, e.y_plain, e.w_ddst);
  e.dw_to_plain = make_reorder(st, e.w_dw, e.w_plain);
  e.w_to_f = make_reorder(st, e.w_plain, e.f_w);
  e.w_to_d = make_reorder(st, e.w_plain, e.d_w);
  auto mem = [&](const memory::desc& d) { return memory(d, st.engine, DNNL_MEMORY_NONE); };
  e.m_f_src = mem(e.f_src), e.m_f_w = mem(e.f_w), e.m_f_dst = mem(e.f_dst);
  e.m_d_dsrc = mem(e.d_dsrc), e.m_d_w = mem(e.d_w), e.m_d_ddst = mem(e.d_ddst);
  e.m_w_src = mem(e.w_src), e.m_w_dw = mem(e.w_dw), e.m_w_ddst = mem(e.w_ddst);
  size_t scratch = 1;
  for (const memory::desc* d : {&e.fwd.scratch, &e.bwd_data.scratch, &e.bwd_weights.scratch, &e.x_to_f.scratch,
                                &e.f_dst_to_y.scratch, &e.dy_to_d.scratch, &e.d_dsrc_to_dx.scratch,
                                &e.x_to_w.scratch, &e.dy_to_w.scratch, &e.dw_to_plain.scratch,
                                &e.w_to_f.scratch, &e.w_to_d.scratch})
    scratch = std::max(scratch, d->get_size());
  e.m_scratch = memory(memory::desc({int64_t(scratch)}, dt::u8, tag::a), st.engine, DNNL_MEMORY_NONE);
  // Reserve every buffer now, so the first real call (and no later one) does not grow them.
  st.scratchpad.reserve(int64_t(scratch));
  e.ok = true;
  return e;
}

// The scratchpad memory object of e, pointing at the thread's scratchpad buffer.
memory& scratch(ThreadState& st, Entry& e) {
  e.m_scratch.set_data_handle(st.scratchpad.reserve(int64_t(e.m_scratch.get_desc().get_size())));
  return e.m_scratch;
}

}  // namespace

bool conv_primitive_wanted(const ConvPrimitiveShape& s) {
  return s.in_channels >= 16 && s.out_channels >= 16;
}

bool conv_primitive_backward_preferred(const ConvPrimitiveShape& s) {
  static const bool avx512 = std::strncmp(onednn_cpu_isa(), "avx512", 6) == 0;
  return avx512 || s.bf16 || s.kernel != 3 || s.stride != 2;
}

ConvPrimitiveWorkspace::ConvPrimitiveWorkspace() = default;
ConvPrimitiveWorkspace::~ConvPrimitiveWorkspace() = default;

ConvPrimitiveWorkspace::State& ConvPrimitiveWorkspace::state() {
  if (!state_) state_ = std::make_unique<State>();
  return *state_;
}

bool conv_primitive_supported(ConvPrimitiveWorkspace& ws, const ConvPrimitiveShape& s) {
  OmpTeam team(s.omp_threads);
  return entry(ws.state(), s).ok;
}

bool conv_primitive_is_winograd(ConvPrimitiveWorkspace& ws, const ConvPrimitiveShape& s) {
  OmpTeam team(s.omp_threads);
  Entry& e = entry(ws.state(), s);
  return e.ok && e.winograd;
}

bool conv_primitive_supported(const ConvPrimitiveShape& s) {
  ConvPrimitiveWorkspace ws;
  return conv_primitive_supported(ws, s);
}
bool conv_primitive_usable(ConvPrimitiveShape s, int threads) {
  ConvPrimitiveWorkspace ws;
  return conv_primitive_usable(ws, s, threads);
}
bool conv_primitive_is_winograd(const ConvPrimitiveShape& s) {
  ConvPrimitiveWorkspace ws;
  return conv_primitive_is_winograd(ws, s);
}

bool conv_winograd_available() {
  // The residual blocks' geometry (the shape Winograd is asked for in practice).
  static const bool available = [] {
    ConvPrimitiveShape s;
    s.n = kCanonicalBatch, s.in_channels = s.out_channels = 64, s.in_h = s.in_w = 8, s.out_h = s.out_w = 6;
    s.kernel = 3, s.winograd = true;
    return conv_primitive_is_winograd(s);
  }();
  return available;
}

const char* onednn_cpu_isa() {
  switch (dnnl::get_effective_cpu_isa()) {
    case dnnl::cpu_isa::sse41: return "sse41";
    case dnnl::cpu_isa::avx: return "avx";
    case dnnl::cpu_isa::avx2: return "avx2";
    case dnnl::cpu_isa::avx2_vnni: return "avx2_vnni";
    case dnnl::cpu_isa::avx512_mic: return "avx512_mic";
    case dnnl::cpu_isa::avx512_mic_4ops: return "avx512_mic_4ops";
    case dnnl::cpu_isa::avx512_core: return "avx512_core";
    case dnnl::cpu_isa::avx512_core_vnni: return "avx512_core_vnni";
    case dnnl::cpu_isa::avx512_core_bf16: return "avx512_core_bf16";
    case dnnl::cpu_isa::avx512_core_amx: return "avx512_core_amx";
    default: return "other";
  }
}

bool conv_primitive_usable(ConvPrimitiveWorkspace& ws, ConvPrimitiveShape s, int threads) {
  if (!conv_primitive_wanted(s)) return false;
  const int64_t n = s.n, parts = n <= 1 ? 1 : threads;
  for (int64_t t = 0; t < parts; ++t) {
    s.n = int(n * (t + 1) / parts - n * t / parts);
    if (s.n > 0 && !conv_primitive_supported(ws, s)) return false;
  }
  return true;
}

void conv_primitive_prepare_weights(ConvPrimitiveWorkspace& ws, ConvPrimitiveShape s, int threads, const float* W,
                                    ConvPrimitiveWeights* w, bool backward_data) {
  // Any chunk's entry has the layer's weight layouts; the last chunk is never empty.
  const int64_t n = s.n, parts = n <= 1 ? 1 : threads;
  s.n = int(n - n * (parts - 1) / parts);
  OmpTeam team(s.omp_threads);
  ThreadState& st = ws.state();
  Entry& e = entry(st, s);
  TT_CHECK(e.ok, "conv_primitive_prepare_weights on an unsupported shape");
  memory& sp = scratch(st, e);
  // A plain layout (identity reorder) is copied, so the copy is always the one used.
  auto copy = [&](Reorder& r, const memory::desc& d, AlignedBytes* out) {
    void* to = out->reserve(int64_t(d.get_size()));
    if (r.identity)
      std::memcpy(to, W, d.get_size());
    else
      reorder(st, r, sp, W, to);
  };
  copy(e.w_to_f, e.f_w, &w->forward);
  w->shared = e.f_w == e.d_w;
  if (!w->shared && backward_data) copy(e.w_to_d, e.d_w, &w->backward_data);
  w->backward_ready = w->shared || backward_data;
  w->prepared = true;
}

void conv_primitive_forward(ConvPrimitiveWorkspace& ws, const ConvPrimitiveShape& s, const float* x,
                            const ConvPrimitiveWeights& w, float* y) {
  OmpTeam team(s.omp_threads);
  ThreadState& st = ws.state();
  Entry& e = entry(st, s);
  TT_CHECK(e.ok, "conv_primitive_forward on an unsupported shape");
  memory& sp = scratch(st, e);
  const void* src = reorder(st, e.x_to_f, sp, x, st.act_a.reserve(int64_t(e.f_src.get_size())));
  void* dst = e.f_dst_to_y.identity ? static_cast<void*>(y) : st.act_b.reserve(int64_t(e.f_dst.get_size()));
  run(st, e.fwd,
      {{DNNL_ARG_SRC, &e.m_f_src, src}, {DNNL_ARG_WEIGHTS, &e.m_f_w, w.forward.data()},
       {DNNL_ARG_DST, &e.m_f_dst, dst}, {DNNL_ARG_SCRATCHPAD, &sp, sp.get_data_handle()}},
      "convolution forward");
  reorder(st, e.f_dst_to_y, sp, dst, y);
}

void conv_primitive_backward(ConvPrimitiveWorkspace& ws, const ConvPrimitiveShape& s, const float* x,
                             const float* dy, const ConvPrimitiveWeights& w, float* dW, float* dx) {
  OmpTeam team(s.omp_threads);
  ThreadState& st = ws.state();
  Entry& e = entry(st, s);
  TT_CHECK(e.ok, "conv_primitive_backward on an unsupported shape");
  memory& sp = scratch(st, e);
  // Weights: src in act_a, diff_dst in act_c.
  const void* src = reorder(st, e.x_to_w, sp, x, st.act_a.reserve(int64_t(e.w_src.get_size())));
  const void* ddst_w = reorder(st, e.dy_to_w, sp, dy, st.act_c.reserve(int64_t(e.w_ddst.get_size())));
  void* dw = e.dw_to_plain.identity ? static_cast<void*>(dW) : st.dw.reserve(int64_t(e.w_dw.get_size()));
  run(st, e.bwd_weights,
      {{DNNL_ARG_SRC, &e.m_w_src, src}, {DNNL_ARG_DIFF_DST, &e.m_w_ddst, ddst_w},
       {DNNL_ARG_DIFF_WEIGHTS, &e.m_w_dw, dw}, {DNNL_ARG_SCRATCHPAD, &sp, sp.get_data_handle()}},
      "convolution backward weights");
  reorder(st, e.dw_to_plain, sp, dw, dW);
  if (!dx) return;
  TT_CHECK(w.backward_ready, "conv_primitive_backward: the forward prepared no backward-data weights (was "
           "ExecContext::conv_backward changed between the forward and the backward?)");
  // Data: the reordered dy is shared when both primitives take the same layout (the usual case);
  // diff_src goes to act_a (src is no longer needed).
  const void* ddst = e.d_ddst == e.w_ddst
                         ? ddst_w
                         : reorder(st, e.dy_to_d, sp, dy, st.act_b.reserve(int64_t(e.d_ddst.get_size())));
  void* dsrc = e.d_dsrc_to_dx.identity ? static_cast<void*>(dx) : st.act_a.reserve(int64_t(e.d_dsrc.get_size()));
  run(st, e.bwd_data,
      {{DNNL_ARG_DIFF_DST, &e.m_d_ddst, ddst},
       {DNNL_ARG_WEIGHTS, &e.m_d_w, w.shared ? w.forward.data() : w.backward_data.data()},
       {DNNL_ARG_DIFF_SRC, &e.m_d_dsrc, dsrc}, {DNNL_ARG_SCRATCHPAD, &sp, sp.get_data_handle()}},
      "convolution backward data");
  reorder(st, e.d_dsrc_to_dx, sp, dsrc, dx);
}

}  // namespace transteleop
