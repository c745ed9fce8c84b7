// bench/train: one full Transteleop train step (STN on, forward + backward + Adam(0.5, 0.999)),
// for the compact and paper variants, at 1 and 2 threads, fp32 and bf16, and the same step in
// PyTorch (bench/torch_peer.py, Debian's python3-torch, tuned as its users run it) in the same
// run. Prints median images/s, peak RSS, the ratio ours / PyTorch and the OpenBLAS kernel
// PyTorch's linear layers ran on.
//
//   bench_train [--batch 32] [--steps 5] [--variants compact,paper] [--threads 1,2]
//               [--rounds 1] [--no-bf16] [--no-direct] [--no-torch] [--fp32p]
// Rows: fp32 (default kernels: Winograd for the 3x3 stride-1 convs), fp32d (direct kernels only,
// the algorithm PyTorch uses), bf16 (bf16 matrix inputs, fp32 accumulation); with --fp32p also
// fp32p: fp32 with every primitive layer's backward on the oneDNN primitives (on CPUs without
// AVX-512 the default runs the 3x3 stride-2 layers' backward on im2col + sgemm instead).
// Each configuration runs in its own child process so its peak RSS is its own.
#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "nn/kernels/conv_primitive.h"
#include "nn/kernels/gemm.h"
#include "nn/net/transteleop_net.h"
#include "train/losses/transteleop_loss.h"
#include "train/optim/adam.h"

using namespace transteleop;

namespace {

struct Result {
  double img_per_s = 0;
  double peak_rss_mb = 0;
  bool ok = false;
};

// Runs in the child: the timed train steps; prints the median step time to fd.
void child_step(TransteleopVariant variant, int threads, bool bf16, bool winograd, ExecContext::ConvBackward cb,
                int batch, int steps, int fd) {
  TransteleopConfig cfg;
  cfg.variant = variant;
  TransteleopNet net(cfg);
  Rng rng(1);
  net.init(&rng);
  ThreadPool pool(threads);
  ExecContext ctx(&pool);
  ctx.bf16 = bf16;
  ctx.winograd = winograd;
  ctx.conv_backward = cb;
  Adam adam(net.params(), AdamOptions{});
  Tensor x({batch, 1, 96, 96}), target({batch, 1, 96, 96}), alpha({batch, 1, 96, 96}), tj({batch, 22});
  for (int64_t i = 0; i < x.size(); ++i) {
    x[i] = float(rng.uniform(-1, 1));
    target[i] = float(rng.uniform(-1, 1));
    alpha[i] = float(rng.uniform(0, 1));
  }
  for (int64_t i = 0; i < tj.size(); ++i) tj[i] = float(rng.uniform(0, 1));
  Tensor d_image, d_joints;
  auto params = net.params();
  auto step = [&] {
    zero_grads(params, pool);  // as the models' train_step
    auto out = net.forward(ctx, x, &rng);
    hand_loss({}, *out.image, *out.joints, target, alpha, tj, &d_image, &d_joints);
    net.backward(ctx, d_image, d_joints);
    adam.step(pool);
  };
  step();  // warm-up: buffers reach their steady-state sizes, oneDNN kernels are generated
  std::vector<double> times;
  for (int s = 0; s < steps; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    step();
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  const std::string msg = std::to_string(times[times.size() / 2]) + "\n";
  if (write(fd, msg.data(), msg.size()) < 0) _exit(3);
}

// Forks; the child runs fn(write_fd) (or execs argv if given, with `env` added to the
// environment); returns its output and peak RSS.
template <typename F>
std::string run_child(F&& fn, const std::vector<std::string>& argv, double* peak_rss_mb, bool* ok,
                      const std::vector<std::string>& env = {}) {
  int p[2];
  if (pipe(p) != 0) return "";
  const pid_t pid = fork();
  if (pid == 0) {
    close(p[0]);
    if (!argv.empty()) {
      dup2(p[1], 1);
      for (const std::string& kv : env) putenv(const_cast<char*>(kv.c_str()));
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    fn(p[1]);
    _exit(0);
  }
  close(p[1]);
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = read(p[0], buf, sizeof buf)) > 0) out.append(buf, n);
  close(p[0]);
  int status = 0;
  struct rusage ru;
  wait4(pid, &status, 0, &ru);
  *peak_rss_mb = ru.ru_maxrss / 1024.0;
  *ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  return out;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, ',');) v.push_back(t);
  return v;
}

}  // namespace

// Tuned malloc: keep large blocks (oneDNN's per-call packing buffers, PyTorch's activations and
// gradients) in the heap instead of mmap/munmap per call, which costs a page fault per 4 KiB
// every step. Our children inherit the mallopt calls of main() (our steady-state step allocates
// nothing, so these only cover oneDNN's buffers). The PyTorch child is tuned as PyTorch's users
// tune glibc, through its environment tunables (read at its start-up): no mmap at all, and a trim
// threshold above the machine's memory, so that the gradients and Adam temporaries freed at the
// top of the heap (over 1 GiB a step for the paper variant's FC layers) stay for the next step
// instead of being returned and faulted in again.
constexpr int kMallocThreshold = 1 << 30;
constexpr unsigned long long kTorchTrimThreshold = 1ULL << 36;
const std::vector<std::string> kTunedMallocEnv{
    "GLIBC_TUNABLES=glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=" + std::to_string(kTorchTrimThreshold)};

struct TorchResult : Result {
  std::string blas;            // the peer's "blas ..." line: the OpenBLAS kernel it ran
  double faults_per_step = 0;  // minor page faults per timed step
};

// The value after `key ` on the line of `out` that holds it; "" if none.
std::string field(const std::string& out, const std::string& key) {
  const auto pos = out.find(key + " ");
  if (pos == std::string::npos) return "";
  const auto begin = pos + key.size() + 1;
  return out.substr(begin, out.find_first_of(" \n", begin) - begin);
}

// Runs the PyTorch peer; returns its images/s (0 on failure), peak RSS and OpenBLAS kernel.
TorchResult run_torch(const std::string& script, const std::string& variant, int threads, int batch,
                      int steps, bool tuned_malloc) {
  TorchResult r;
  // torch.set_num_threads sets the OpenMP team only; Debian's torch multiplies its linear layers
  // with OpenBLAS (pthread build), which otherwise takes every core. OPENBLAS_CORETYPE and
  // OPENBLAS_L2_SIZE are the peer's own business (bench/torch_peer.py --blas).
  std::vector<std::string> env = tuned_malloc ? kTunedMallocEnv : std::vector<std::string>{};
  env.push_back("OPENBLAS_NUM_THREADS=" + std::to_string(threads));
  env.push_back("OMP_NUM_THREADS=" + std::to_string(threads));
  const std::string out = run_child([](int) {},
                                    {"/usr/bin/python3", script, "--variant", variant, "--threads",
                                     std::to_string(threads), "--batch", std::to_string(batch),
                                     "--steps", std::to_string(steps)},
                                    &r.peak_rss_mb, &r.ok, env);
  const std::string ips = field(out, "img_per_s"), faults = field(out, "minflt_per_step");
  if (r.ok && !ips.empty()) r.img_per_s = std::stod(ips);
  if (r.ok && !faults.empty()) r.faults_per_step = std::stod(faults);
  const auto blas = out.find("blas ");
  if (blas != std::string::npos) r.blas = out.substr(blas + 5, out.find('\n', blas) - blas - 5);
  return r;
}

// /proc/cpuinfo's first model name.
std::string cpu_model() {
  FILE* f = std::fopen("/proc/cpuinfo", "r");
  if (!f) return "unknown";
  char line[512];
  std::string model = "unknown";
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, "model name", 10) == 0) {
      const char* colon = std::strchr(line, ':');
      if (colon) model = std::string(colon + 2, std::strcspn(colon + 2, "\n"));
      break;
    }
  }
  std::fclose(f);
  return model;
}

double load_average_1min() {
  double l[1] = {0};
  return getloadavg(l, 1) == 1 ? l[0] : -1;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, kMallocThreshold);
  mallopt(M_TRIM_THRESHOLD, kMallocThreshold);
  int batch = 32, steps = 5, rounds = 1;
  std::vector<std::string> variants{"compact", "paper"};
  std::vector<int> thread_counts{1, 2};
  bool bf16 = true, torch = true, direct = true, fp32p = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--batch") batch = std::stoi(next());
    else if (a == "--steps") steps = std::stoi(next());
    else if (a == "--rounds") rounds = std::max(1, std::stoi(next()));
    else if (a == "--variants") variants = split(next());
    else if (a == "--threads") {
      thread_counts.clear();
      for (auto& t : split(next())) thread_counts.push_back(std::stoi(t));
    } else if (a == "--no-bf16") bf16 = false;
    else if (a == "--no-torch") torch = false;
    else if (a == "--no-direct") direct = false;
    else if (a == "--fp32p") fp32p = true;
    else {
      std::fprintf(stderr, "unknown option '%s' (expected --batch, --steps, --rounds, --variants, "
                   "--threads, --no-bf16, --no-direct, --no-torch, --fp32p)\n", a.c_str());
      return 2;
    }
  }
  const std::string script = std::string(TT_SOURCE_DIR) + "/bench/torch_peer.py";
  std::printf("Transteleop train step, STN on, batch %d, median of %d steps (after 1 warm-up), %d round(s)\n",
              batch, steps, rounds);
  std::printf("CPU: %s; oneDNN ISA %s; bf16 kernels %s; Winograd kernels %s\n", cpu_model().c_str(),
              onednn_cpu_isa(), bf16_kernels_native() ? "native" : "none (bf16 emulated: slower than fp32)",
              conv_winograd_available() ? "oneDNN's" : "ours (F(2x2, 3x3); oneDNN has none here)");
  std::printf("PyTorch: 'torch' with malloc tuned as its users tune it (the ratio's peer; 'flt/step' its\n"
              "page faults per step), 'torch-def' with glibc's default malloc; both on the OpenBLAS kernel\n"
              "printed below the table. load = 1-minute load average when the row was printed.\n"
              "With --rounds R every configuration (PyTorch and ours) runs once per round, in turn, and\n"
              "each row gives medians over the rounds; 'ratio' is the median of the per-round ratios\n"
              "ours / PyTorch (both measured minutes apart), 'min-max' its range.\n");
  std::printf("%-8s %-7s %-5s %10s %8s %11s %8s %8s %9s %6s %11s %5s\n", "variant", "threads", "prec",
              "ours img/s", "ours MB", "torch img/s", "torch MB", "flt/step", "torch-def", "ratio", "min-max",
              "load");
  std::vector<std::string> torch_blas;  // the distinct kernels the PyTorch runs reported
  for (const std::string& v : variants) {
    const TransteleopVariant variant = v == "paper" ? TransteleopVariant::kPaper : TransteleopVariant::kCompact;
    for (int t : thread_counts) {
      // fp32: the default kernels (Winograd for the 3x3 stride-1 convs); fp32d: direct kernels
      // only (PyTorch's algorithm); bf16: bf16 matrix inputs (direct kernels).
      std::vector<std::string> precs{"fp32"};
      if (fp32p) precs.push_back("fp32p");
      if (direct) precs.push_back("fp32d");
      if (bf16) precs.push_back("bf16");
      std::vector<double> torch_ips, torch_mb, torch_faults, torch_def_ips;
      std::vector<std::vector<double>> ours_ips(precs.size()), ours_mb(precs.size()), ratios(precs.size());
      for (int round = 0; round < rounds; ++round) {
        double torch_now = 0;
        if (torch) {
          const TorchResult tr = run_torch(script, v, t, batch, steps, true);
          const TorchResult td = run_torch(script, v, t, batch, steps, false);
          torch_now = tr.img_per_s;
          torch_ips.push_back(tr.img_per_s), torch_mb.push_back(tr.peak_rss_mb);
          torch_faults.push_back(tr.faults_per_step);
          torch_def_ips.push_back(td.img_per_s);
          for (const std::string& blas : {tr.blas, td.blas})
            if (std::find(torch_blas.begin(), torch_blas.end(), blas) == torch_blas.end()) torch_blas.push_back(blas);
        }
        for (size_t k = 0; k < precs.size(); ++k) {
          const std::string& prec = precs[k];
          Result r;
          const std::string out = run_child(
              [&](int fd) {
                child_step(variant, t, prec == "bf16", prec == "fp32" || prec == "fp32p",
                           prec == "fp32p" ? ExecContext::ConvBackward::kPrimitives : ExecContext::ConvBackward::kAuto,
                           batch, steps, fd);
              },
              {},
              &r.peak_rss_mb, &r.ok);
          if (r.ok) r.img_per_s = batch / std::stod(out);
          ours_ips[k].push_back(r.img_per_s), ours_mb[k].push_back(r.peak_rss_mb);
          if (torch_now > 0) ratios[k].push_back(r.img_per_s / torch_now);
        }
      }
      for (size_t k = 0; k < precs.size(); ++k) {
        const auto [lo, hi] = ratios[k].empty() ? std::pair<double, double>{0, 0}
                                                : std::pair<double, double>{
                                                      *std::min_element(ratios[k].begin(), ratios[k].end()),
                                                      *std::max_element(ratios[k].begin(), ratios[k].end())};
        char range[32];
        std::snprintf(range, sizeof range, "%.2f-%.2f", lo, hi);
        std::printf("%-8s %-7d %-5s %10.2f %8.0f %11.2f %8.0f %8.0f %9.2f %6.2f %11s %5.2f\n", v.c_str(), t,
                    precs[k].c_str(), median(ours_ips[k]), median(ours_mb[k]), median(torch_ips),
                    median(torch_mb), median(torch_faults), median(torch_def_ips), median(ratios[k]), range,
                    load_average_1min());
      }
      std::fflush(stdout);
    }
  }
  for (const std::string& blas : torch_blas)
    std::printf("PyTorch's OpenBLAS: %s\n", blas.empty() ? "not reported (the peer failed?)" : blas.c_str());
  return 0;
}
