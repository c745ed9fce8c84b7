// bench/infer: single-frame latency of the inference path (STN + encoder + embedding + joint
// module, no decoder; runtime/engine.h) of the compact and paper variants, at 1 and 2 threads,
// fp32 and bf16, and in the same run the same path in PyTorch (bench/torch_infer_peer.py, Debian's
// python3-torch, eval mode, tuned as bench/train tunes its peer) and our exported ONNX model in
// ONNX Runtime (bench/ort_peer.mjs, npm onnxruntime-node, every graph optimization). Also the
// machine's weight-streaming bandwidth (gemv_f32, the engine's fp32 matrix-vector product, over a
// 1 GB matrix on 2 MiB pages, and a plain read of the same matrix four rows at a time) and the
// paper variant's latency limit from each (its weight bytes / bandwidth: at batch 1 every weight
// is read once per frame), measured again right after each paper row.
//
//   bench_infer [--variants compact,paper] [--threads 1,2] [--precisions fp32,bf16]
//               [--frames N] [--no-peers]
// --frames sets the timed frames of every variant (default 200 compact, 30 paper), each after
// frames/10 (at least 2) warm-up frames. Random weights (the release init, BatchNorm statistics
// from a few training-mode batches): latency does not depend on the values. The peers run fp32
// (a bf16 row is compared with the peers' fp32 figures); each (variant, threads) runs PyTorch,
// then ONNX Runtime, then ours, so a row's ratios come from runs seconds apart.
#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/large_page_buffer.h"
#include "core/rng.h"
#include "core/thread_pool.h"
#include "nn/exec_context.h"
#include "nn/kernels/conv_primitive.h"
#include "nn/net/transteleop_net.h"
#include "render/shadow_builtin.h"
#include "runtime/engine.h"
#include "runtime/gemv.h"
#include "runtime/model_export.h"
#include "runtime/onnx_export.h"

using namespace transteleop;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kImageSize = 96;

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, ',');) v.push_back(t);
  return v;
}

// The value of /proc/cpuinfo's first line starting with `key`.
std::string cpuinfo(const std::string& key) {
  std::ifstream f("/proc/cpuinfo");
  for (std::string line; std::getline(f, line);)
    if (line.rfind(key, 0) == 0) {
      const auto colon = line.find(':');
      return colon == std::string::npos ? "" : line.substr(colon + 2);
    }
  return "";
}

// The flags among `wanted` that /proc/cpuinfo lists, and the ones it does not.
std::string flag_summary(const std::vector<std::string>& wanted) {
  std::stringstream ss(" " + cpuinfo("flags") + " ");
  std::vector<std::string> flags;
  for (std::string f; ss >> f;) flags.push_back(f);
  std::string has, lacks;
  for (const std::string& w : wanted) {
    std::string& to = std::find(flags.begin(), flags.end(), w) != flags.end() ? has : lacks;
    to += (to.empty() ? "" : " ") + w;
  }
  return str(has.empty() ? "none" : has, "; no ", lacks.empty() ? "-" : lacks);
}

double load_average_1min() {
  double l[1] = {0};
  return getloadavg(l, 1) == 1 ? l[0] : -1;
}

struct Latency {
  double median_ms = 0, p99_ms = 0;
};

// Median and nearest-rank 99th percentile, as the peers compute them.
Latency latency_of(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  const size_t n = ms.size();
  const size_t rank = size_t(std::ceil(0.99 * double(n)));
  return {ms[n / 2], ms[std::min(n - 1, rank == 0 ? 0 : rank - 1)]};
}

// Runs argv (argv[0] looked up on PATH) with `env` added to the environment; returns its
// standard output (its standard error goes to ours) and whether it exited 0.
std::string run_child(const std::vector<std::string>& argv, const std::vector<std::string>& env,
                      bool* ok) {
  int p[2];
  if (pipe(p) != 0) throw Error("bench_infer: pipe() failed");
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(p[0]);
    dup2(p[1], 1);
    for (const std::string& kv : env) putenv(const_cast<char*>(kv.c_str()));
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    std::fprintf(stderr, "bench_infer: cannot run '%s': %s\n", args[0], std::strerror(errno));
    _exit(127);
  }
  close(p[1]);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = read(p[0], buf, sizeof buf)) > 0;) out.append(buf, size_t(n));
  close(p[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  *ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  return out;
}

// The line of `out` that starts with `prefix`; "" if none.
std::string line_with(const std::string& out, const std::string& prefix) {
  std::stringstream ss(out);
  for (std::string line; std::getline(ss, line);)
    if (line.rfind(prefix, 0) == 0) return line;
  return "";
}

// The word after `key ` in `line`; "" if none.
std::string field(const std::string& line, const std::string& key) {
  const auto pos = (" " + line).find(" " + key + " ");
  if (pos == std::string::npos) return "";
  const auto begin = pos + key.size() + 1;
  return line.substr(begin, line.find(' ', begin) - begin);
}

struct PeerResult {
  std::optional<Latency> latency;  // empty when the peer failed
  std::string how;                 // PyTorch: the way that was fastest; ONNX Runtime: its version
  std::string blas;                // PyTorch: the OpenBLAS kernel line
};

PeerResult parse_peer(const std::string& out, bool ok, const std::string& result_prefix) {
  PeerResult r;
  const std::string line = line_with(out, result_prefix);
  const std::string med = field(line, "median_ms"), p99 = field(line, "p99_ms");
  if (ok && !med.empty() && !p99.empty()) r.latency = Latency{std::stod(med), std::stod(p99)};
  return r;
}

// malloc tuned as bench/train tunes its PyTorch peer (glibc tunables, read at its start-up): no
// mmap, and memory freed at the top of the heap kept, so each frame's activations do not fault
// pages in again.
const std::string kTunedMallocEnv =
    "GLIBC_TUNABLES=glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=" +
    std::to_string(1ULL << 36);

PeerResult run_torch(const std::string& variant, int threads, int frames, int warmup,
                     const std::string& input) {
  // torch.set_num_threads sets the OpenMP team only; Debian's OpenBLAS (pthreads) would take every
  // core for the linear layers otherwise.
  const std::vector<std::string> env{kTunedMallocEnv, str("OPENBLAS_NUM_THREADS=", threads),
                                     str("OMP_NUM_THREADS=", threads)};
  bool ok = false;
  const std::string out =
      run_child({"/usr/bin/python3", str(TT_SOURCE_DIR, "/bench/torch_infer_peer.py"), "--variant",
                 variant, "--threads", std::to_string(threads), "--frames", std::to_string(frames),
                 "--warmup", std::to_string(warmup), "--input", input},
                env, &ok);
  PeerResult r = parse_peer(out, ok, "best ");
  r.how = field(line_with(out, "best "), "best");
  const std::string blas = line_with(out, "blas ");
  r.blas = blas.empty() ? "" : blas.substr(5);
  return r;
}

PeerResult run_ort(const std::string& onnx, int threads, int frames, int warmup,
                   const std::string& input) {
  bool ok = false;
  const std::string out = run_child({"node", str(TT_SOURCE_DIR, "/bench/ort_peer.mjs"), onnx, input,
                                     "--threads", std::to_string(threads), "--frames",
                                     std::to_string(frames), "--warmup", std::to_string(warmup)},
                                    {}, &ok);
  PeerResult r = parse_peer(out, ok, "ort ");
  r.how = field(line_with(out, "ort "), "ort");
  return r;
}

// Both peers must start, or the bench stops before measuring anything and says what to install.
void check_peers() {
  bool ok = false;
  run_child({"/usr/bin/python3", str(TT_SOURCE_DIR, "/bench/torch_infer_peer.py"), "check"}, {},
            &ok);
  if (!ok)
    throw Error(
        "bench_infer: the PyTorch peer cannot start (/usr/bin/python3 with Debian's python3-torch; "
        "scripts/setup.sh installs it); run with --no-peers to time our engine alone");
  run_child({"node", str(TT_SOURCE_DIR, "/bench/ort_peer.mjs"), "check"}, {}, &ok);
  if (!ok)
    throw Error(
        "bench_infer: the ONNX Runtime peer cannot start (node and npm onnxruntime-node@1.30.0: "
        "scripts/setup.sh installs node, scripts/setup_onnxruntime.sh the package; or set "
        "TT_ONNXRUNTIME_MODULES to its node_modules); run with --no-peers to time our engine "
        "alone");
}

// A crop-like input: a blob of values in [-1, 1) on a +1 background (tests/runtime/test_models.h).
std::vector<float> crop_like_input(uint64_t seed) {
  Rng rng(seed);
  const int S = kImageSize;
  std::vector<float> x(size_t(S) * S, 1.f);
  const double cx = rng.uniform(0.35, 0.65) * S, cy = rng.uniform(0.35, 0.65) * S;
  for (int i = 0; i < S; ++i)
    for (int j = 0; j < S; ++j) {
      const double d = std::hypot(i - cy, j - cx) / S;
      if (d < 0.3) x[size_t(i) * S + j] = float(-0.8 + 2.0 * d + rng.uniform(-0.05, 0.05));
    }
  return x;
}

// A generator of `variant` (STN on) with the release init and BatchNorm running statistics of a
// few training-mode batches of crop-like inputs, folded to the fp32 inference model.
InferenceModel random_folded_model(TransteleopVariant variant) {
  TransteleopConfig cfg;
  cfg.variant = variant;
  cfg.decoder = false;  // export leaves it out; so does the generator here, to spare its memory
  TransteleopNet net(cfg);
  Rng rng(1);
  net.init(&rng);
  // Running statistics from zero, unbiased afterwards (momentum 0.1: weight 1 - 0.9^steps).
  for (const ParamRef& b : net.buffers()) b.value->zero();
  const int steps = 3, N = 2, S = kImageSize;
  {
    ThreadPool pool(2);
    ExecContext ctx(&pool);
    ctx.training = true;
    Tensor batch({N, 1, S, S});
    for (int step = 0; step < steps; ++step) {
      for (int n = 0; n < N; ++n) {
        const std::vector<float> x = crop_like_input(100 + step * N + n);
        std::copy(x.begin(), x.end(), batch.data() + int64_t(n) * S * S);
      }
      net.forward(ctx, batch, &rng);
    }
  }
  const float unbias = float(1.0 / (1.0 - std::pow(0.9, steps)));
  for (const ParamRef& b : net.buffers())
    for (int64_t i = 0; i < b.value->size(); ++i) (*b.value)[i] *= unbias;
  NamedTensors tensors;
  for (const ParamRef& p : net.params()) tensors[p.name] = p.value;
  for (const ParamRef& b : net.buffers()) tensors[b.name] = b.value;
  const ReleaseJointLimits lim = shadow_release_joint_limits();
  ModelInfo info;
  info.model_kind = "transteleop";
  info.joint_names = shadow_release_joint_names();
  info.lower_rad.assign(lim.lower_rad.data(), lim.lower_rad.data() + lim.lower_rad.size());
  info.upper_rad.assign(lim.upper_rad.data(), lim.upper_rad.data() + lim.upper_rad.size());
  info.config_digest = "00000000";
  info.source = "bench_infer (random weights)";
  const JointOutputMap joint_map =
      JointOutputMap::with_limits(JointOutput::kNormalized, info.lower_rad, info.upper_rad);
  return fold_transteleop(cfg, tensors, joint_map, std::move(info));
}

// Bytes of weights one frame reads (biases aside): 4 per weight in fp32, 2 in bf16.
double weight_bytes(const InferenceModel& m, ModelPrecision p) {
  double n = 0;
  for (const FoldedLayer& l : m.layers) n += double(l.weight.size());
  return n * (p == ModelPrecision::kBf16 ? 2 : 4);
}

// The sum of rows [r0, r1) of W, four rows at a time (a remainder of rows is left out): a plain
// read of four streams, the rate the memory gives one core's loads with nothing else to do. 16
// floats a step per row (one AVX-512 register, two AVX2 ones).
float sum_rows4(const float* W, int64_t cols, int64_t r0, int64_t r1) {
  typedef float v16f __attribute__((vector_size(64), aligned(4)));
  const auto load = [](const float* p) {
    v16f v;
    std::memcpy(&v, p, sizeof v);
    return v;
  };
  v16f a0 = {}, a1 = {}, a2 = {}, a3 = {};
  for (int64_t r = r0; r + 4 <= r1; r += 4) {
    const float* w = W + r * cols;
    for (int64_t i = 0; i + 16 <= cols; i += 16) {
      a0 += load(w + i);
      a1 += load(w + cols + i);
      a2 += load(w + 2 * cols + i);
      a3 += load(w + 3 * cols + i);
    }
  }
  const v16f a = (a0 + a1) + (a2 + a3);
  float total = 0;
  for (int k = 0; k < 16; ++k) total += a[k];
  return total;
}

struct Bandwidth {
  int threads = 1;
  double gemv_gb_per_s = 0;   // gemv_f32, the engine's fp32 linear-layer kernel
  double read4_gb_per_s = 0;  // sum_rows4: what the memory gives one core's loads
};

// GB/s of gemv_f32 and of sum_rows4 over a (rows, cols) fp32 matrix (about 1 GB) on 2 MiB pages
// as the engine keeps its weights, its rows split over `threads`: the median of 7 passes after
// one that pages the matrix in.
Bandwidth streaming_bandwidth(int threads) {
  const int64_t rows = 16384, cols = 16384;
  LargePageBuffer<float> W(size_t(rows * cols));
  std::vector<float> x(static_cast<size_t>(cols)), y(static_cast<size_t>(rows));
  const std::vector<float> bias(static_cast<size_t>(rows), 0.f);
  for (size_t i = 0; i < W.size(); ++i) W.data()[i] = float(i % 7) * 0.125f;
  for (size_t i = 0; i < x.size(); ++i) x[i] = float(i % 5) * 0.25f;
  ThreadPool pool(threads);
  std::vector<float> sums(size_t(threads), 0.f);
  const auto gb_per_s = [&](auto&& pass) {
    std::vector<double> s;
    for (int rep = 0; rep < 8; ++rep) {
      const auto t0 = Clock::now();
      pool.parallel_for(rows, pass, 8);
      if (rep > 0) s.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    std::sort(s.begin(), s.end());
    return double(W.size()) * 4 / s[s.size() / 2] / 1e9;
  };
  Bandwidth b;
  b.threads = threads;
  b.gemv_gb_per_s = gb_per_s([&](int64_t r0, int64_t r1, int) {
    gemv_f32(W.data(), x.data(), bias.data(), cols, r0, r1, y.data());
  });
  b.read4_gb_per_s = gb_per_s(
      [&](int64_t r0, int64_t r1, int t) { sums[size_t(t)] += sum_rows4(W.data(), cols, r0, r1); });
  if (!std::isfinite(y[rows - 1]) || !std::isfinite(sums[0]))
    throw Error("bench_infer: the streaming passes are not finite");
  return b;
}

// Our engine on `model` at `threads`: warm-up frames (beyond the one construction runs), then
// `frames` timed frames one at a time.
Latency time_engine(const InferenceModel& model, int threads, int frames, int warmup,
                    const std::vector<float>& input, std::string* precision) {
  InferenceEngine engine(model, EngineOptions{.threads = threads});
  *precision = engine.precision_description();
  std::vector<float> joints(size_t(model.joints()));
  for (int f = 0; f < warmup; ++f) engine.run(input.data(), joints.data());
  std::vector<double> ms;
  for (int f = 0; f < frames; ++f) {
    const auto t0 = Clock::now();
    engine.run(input.data(), joints.data());
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  for (float j : joints)
    if (!std::isfinite(j)) throw Error("bench_infer: our engine's joints are not finite");
  return latency_of(ms);
}

// A peer's median and p99; "-" when the peers did not run (a failed peer stops the bench).
std::string cell(const std::optional<Latency>& l) {
  if (!l) return str("        -", "         ");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%9.2f %8.2f", l->median_ms, l->p99_ms);
  return buf;
}

std::string ratio(const std::optional<Latency>& peer, const Latency& ours) {
  if (!peer) return "     -";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%6.2f", peer->median_ms / ours.median_ms);
  return buf;
}

// The input and the ONNX models, in a folder of /tmp removed on every way out.
struct TempDir {
  TempDir() {
    char name[] = "/tmp/bench_infer.XXXXXX";
    if (!mkdtemp(name)) throw Error("bench_infer: cannot make a temporary folder in /tmp");
    path = name;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::filesystem::path path;
};

struct Options {
  std::vector<std::string> variants{"compact", "paper"};
  std::vector<int> threads{1, 2};
  std::vector<std::string> precisions{"fp32", "bf16"};
  int frames = 0;  // 0: 200 compact, 30 paper
  bool peers = true;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw Error(str("bench_infer: ", a, " needs a value"));
      return argv[++i];
    };
    if (a == "--variants")
      o.variants = split(next());
    else if (a == "--precisions")
      o.precisions = split(next());
    else if (a == "--threads") {
      o.threads.clear();
      for (const std::string& t : split(next())) o.threads.push_back(std::stoi(t));
    } else if (a == "--frames")
      o.frames = std::stoi(next());
    else if (a == "--no-peers")
      o.peers = false;
    else
      throw Error(str("bench_infer: unknown option '", a,
                      "' (expected --variants, --threads, --precisions, ",
                      "--frames, --no-peers)"));
  }
  for (const std::string& v : o.variants)
    if (v != "compact" && v != "paper")
      throw Error(str("bench_infer: --variants: '", v, "', expected compact or paper"));
  for (const std::string& p : o.precisions)
    if (p != "fp32" && p != "bf16")
      throw Error(str("bench_infer: --precisions: '", p, "', expected fp32 or bf16"));
  for (int t : o.threads)
    if (t < 1 || t > 256) throw Error(str("bench_infer: --threads: ", t, ", expected 1..256"));
  if (o.frames < 0) throw Error(str("bench_infer: --frames: ", o.frames, ", expected at least 1"));
  return o;
}

int run(const Options& o) {
  std::printf(
      "Transteleop inference path (STN + encoder + embedding + joint module), batch 1, one frame "
      "at a time\n");
  std::printf("CPU: %s; flags: %s; oneDNN ISA %s; bf16 %s\n", cpuinfo("model name").c_str(),
              flag_summary({"avx2", "avx512f", "avx512_bf16", "amx_bf16", "amx_tile"}).c_str(),
              onednn_cpu_isa(), cpu_has_native_bf16() ? "native" : "emulated");
  if (o.peers) check_peers();

  // The streaming limit first, before the models take memory.
  std::vector<Bandwidth> bandwidth;
  for (int t : o.threads) bandwidth.push_back(streaming_bandwidth(t));
  for (const Bandwidth& b : bandwidth)
    std::printf(
        "Weight streaming over a 1.07 GB fp32 matrix on 2 MiB pages, %d thread%s: gemv_f32 %.1f GB/s; a plain "
        "read of 4 rows at a time %.1f GB/s\n",
        b.threads, b.threads == 1 ? "" : "s", b.gemv_gb_per_s, b.read4_gb_per_s);

  const TempDir temp;
  const std::filesystem::path& dir = temp.path;
  const std::vector<float> input = crop_like_input(7);
  const std::string input_path = (dir / "input.f32").string();
  {
    std::ofstream f(input_path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(input.data()),
            std::streamsize(input.size() * sizeof(float)));
    if (!f) throw Error(str("bench_infer: cannot write '", input_path, "'"));
  }

  std::printf(
      "Latency in ms (median, nearest-rank p99) of N frames after N/10 (at least 2) warm-up\n"
      "frames. The peers run fp32 (a bf16 row is against their fp32): PyTorch 1.13 (Debian\n"
      "python3-torch), the fastest of its ways (bench/torch_infer_peer.py, named below); ONNX\n"
      "Runtime on our exported ONNX, graph optimizations all. 'x torch', 'x ort' = the peer's\n"
      "median / ours (above 1: ours is faster). load = 1-minute load average at the row.\n");
  std::printf("%-8s %-3s %-4s %5s | %9s %8s | %9s %8s | %9s %8s | %6s %6s | %5s\n", "variant",
              "thr", "prec", "N", "ours med", "p99", "torch med", "p99", "ort med", "p99",
              "x torch", "x ort", "load");
  std::vector<std::string> notes;
  struct PaperRow {
    int threads;
    std::string prec;
    double median_ms;
    Bandwidth bandwidth;
  };
  std::vector<PaperRow> paper_rows;
  double paper_bytes_fp32 = 0, paper_bytes_bf16 = 0;
  for (const std::string& v : o.variants) {
    const bool paper = v == "paper";
    const int frames = o.frames > 0 ? o.frames : paper ? 30 : 200;
    const int warmup = std::max(2, frames / 10);
    const InferenceModel fp32 =
        random_folded_model(paper ? TransteleopVariant::kPaper : TransteleopVariant::kCompact);
    if (paper) {
      paper_bytes_fp32 = weight_bytes(fp32, ModelPrecision::kFp32);
      paper_bytes_bf16 = weight_bytes(fp32, ModelPrecision::kBf16);
    }
    const std::string onnx = (dir / (v + ".onnx")).string();
    if (o.peers) write_onnx(fp32, onnx);
    for (int t : o.threads) {
      PeerResult torch, ort;
      if (o.peers) {
        torch = run_torch(v, t, frames, warmup, input_path);
        ort = run_ort(onnx, t, frames, warmup, input_path);
        notes.push_back(str(v, " ", t, " thread(s): PyTorch's fastest way '", torch.how,
                            "'; OpenBLAS ", torch.blas.empty() ? "not reported" : torch.blas,
                            "; onnxruntime-node ", ort.how.empty() ? "failed" : ort.how));
        if (!torch.latency || !ort.latency)
          throw Error(str("bench_infer: the ", !torch.latency ? "PyTorch" : "ONNX Runtime",
                          " peer failed on ", v, " at ", t, " thread(s) (its message is above)"));
      }
      for (const std::string& prec : o.precisions) {
        std::string description;
        Latency ours;
        if (prec == "fp32") {
          ours = time_engine(fp32, t, frames, warmup, input, &description);
        } else {
          InferenceModel bf16 = fp32;
          round_weights_to_bf16(&bf16);
          ours = time_engine(bf16, t, frames, warmup, input, &description);
        }
        std::printf("%-8s %-3d %-4s %5d | %9.2f %8.2f | %s | %s | %6s %6s | %5.2f\n", v.c_str(), t,
                    prec.c_str(), frames, ours.median_ms, ours.p99_ms, cell(torch.latency).c_str(),
                    cell(ort.latency).c_str(), ratio(torch.latency, ours).c_str(),
                    ratio(ort.latency, ours).c_str(), load_average_1min());
        std::fflush(stdout);
        if (prec == "bf16") notes.push_back(str("our bf16: ", description));
        // The limit is measured again right after the row, so that the two are side by side.
        if (paper) paper_rows.push_back({t, prec, ours.median_ms, streaming_bandwidth(t)});
      }
    }
    std::filesystem::remove(onnx);
  }
  std::vector<std::string> printed;  // each note once, in the order the rows made them
  for (const std::string& n : notes)
    if (std::find(printed.begin(), printed.end(), n) == printed.end()) {
      std::printf("%s\n", n.c_str());
      printed.push_back(n);
    }
  if (paper_bytes_fp32 > 0) {
    std::printf(
        "Paper variant's weights: %.3f GB fp32, %.3f GB bf16. Streaming limit = weight bytes / "
        "bandwidth measured right after the row, at gemv_f32's rate and at the plain read's:\n",
        paper_bytes_fp32 / 1e9, paper_bytes_bf16 / 1e9);
    for (const PaperRow& r : paper_rows) {
      const Bandwidth& b = r.bandwidth;
      const double bytes = r.prec == "bf16" ? paper_bytes_bf16 : paper_bytes_fp32;
      const double gemv_ms = bytes / (b.gemv_gb_per_s * 1e9) * 1e3;
      const double read_ms = bytes / (b.read4_gb_per_s * 1e9) * 1e3;
      std::printf(
          "  %d thread(s) %s: gemv_f32 %.1f GB/s, read %.1f GB/s: limit %.1f ms (gemv_f32), "
          "%.1f ms (read); ours %.1f ms = %.2fx, %.2fx\n",
          r.threads, r.prec.c_str(), b.gemv_gb_per_s, b.read4_gb_per_s, gemv_ms, read_ms,
          r.median_ms, r.median_ms / gemv_ms, r.median_ms / read_ms);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // As bench/train: keep oneDNN's large buffers in the heap (our run() itself allocates nothing).
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  try {
    return run(parse(argc, argv));
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
