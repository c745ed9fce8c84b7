#!/usr/bin/env python3
"""bench/train's PyTorch peer: the Transteleop train step of tests/train/torch_reference.py (the
same network, loss and Adam(0.5, 0.999)), run the way PyTorch's users run it on this CPU.

  torch_peer.py --variant compact --batch 32 --threads 2 --steps 5 [--blas cpu|env]
      times the full train step (forward + backward + Adam) after one warm-up step and prints
        blas OpenBLAS 0.3.21 kernel Cooperlake (...)        the kernel the timed steps ran on
        torch 1.13.1 variant compact ... img_per_s 17.40 minflt_per_step 120
  torch_peer.py check-blas
      prints the kernel OpenBLAS picked in this environment and checks float32 products against
      a float64 sum; exits 1 if a product is off.

The tuning is the bench's own (bench_train runs this script; tests and CI never do):
- malloc: glibc reads its tunables at start-up, so the caller sets them (bench_train's
  kTunedMallocEnv); minflt_per_step (page faults per step) shows whether they took.
- OpenBLAS: OPENBLAS_CORETYPE forces Debian's DYNAMIC_ARCH OpenBLAS onto one kernel and
  OPENBLAS_L2_SIZE overrides its cache blocking. An environment that sets them for older OpenBLAS
  builds' sake (e.g. Haswell on an AVX-512 CPU) halves the speed of PyTorch's linear layers, and
  a user of this OpenBLAS would unset them. With --blas cpu (the default) the peer first runs
  check-blas in a child with both unset, so that a kernel that crashes or multiplies wrongly
  takes only the child down; if the child's products check out, the peer unsets both before it
  loads torch, else it keeps them and says why. --blas env keeps the environment as it is.
"""
import argparse
import ctypes
import os
import resource
import subprocess
import sys
import time

OPENBLAS_VARS = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")


def openblas_kernel():
    """The loaded OpenBLAS's version line and kernel name (openblas_get_config and
    openblas_get_corename), found among the shared objects this process has mapped: torch loads
    OpenBLAS as the system's libblas.so.3, not under its own name."""
    paths = []
    with open("/proc/self/maps") as maps:
        for line in maps:
            path = line.split()[-1]
            if path.startswith("/") and ".so" in path and path not in paths:
                paths.append(path)
    for path in paths:
        if "blas" not in os.path.basename(path):
            continue
        lib = ctypes.CDLL(path)
        if not hasattr(lib, "openblas_get_corename"):
            continue
        lib.openblas_get_corename.restype = ctypes.c_char_p
        lib.openblas_get_config.restype = ctypes.c_char_p
        version = " ".join(lib.openblas_get_config().decode().split()[:2])
        return version, lib.openblas_get_corename().decode()
    return "no OpenBLAS", "none"


def check_products():
    """float32 products as a linear layer runs them (y = x W^T, dW = dy^T x, dx = dy W), on odd
    sizes and on sizes large enough for OpenBLAS to block and thread them, each against a float64
    sum that does not go through BLAS. Returns an error message, or None when all check out."""
    import torch

    gen = torch.Generator().manual_seed(0)
    for m, k, n in ((37, 515, 131), (64, 1024, 256)):
        x = torch.rand(m, k, generator=gen) * 2 - 1
        w = torch.rand(n, k, generator=gen) * 2 - 1
        dy = torch.rand(m, n, generator=gen) * 2 - 1
        for name, a, b in (("x W^T", x, w.t()), ("dy^T x", dy.t(), x), ("dy W", dy, w)):
            got = (a @ b).double()
            a64, b64 = a.double(), b.double()
            for r0 in range(0, a.shape[0], 8):  # row blocks keep the broadcast product small
                rows = slice(r0, r0 + 8)
                terms = a64[rows].unsqueeze(2) * b64.unsqueeze(0)
                want = terms.sum(1)
                # float32 accumulation error is bounded by a multiple of sum |a| |b|.
                bound = 1e-4 * terms.abs().sum(1) + 1e-30
                if not ((got[rows] - want).abs() <= bound).all():
                    return f"{name} ({m}x{k} by {n}) differs from the float64 sum beyond 1e-4"
    return None


def check_blas():
    error = check_products()  # loads torch, and with it OpenBLAS, as the timed steps do
    version, kernel = openblas_kernel()
    print(f"{version} kernel {kernel}: {error or 'products check out'}")
    return 1 if error else 0


def choose_blas(mode):
    """Decides the OpenBLAS environment before torch is loaded; returns the reason."""
    forced = [f"{v}={os.environ[v]}" for v in OPENBLAS_VARS if v in os.environ]
    if mode == "env" or not forced:
        return "environment as given" + (f": {', '.join(forced)}" if forced else "")
    env = {k: v for k, v in os.environ.items() if k not in OPENBLAS_VARS}
    child = subprocess.run([sys.executable, os.path.abspath(__file__), "check-blas"], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    found = child.stdout.strip().splitlines()[-1:] or [f"exit status {child.returncode}"]
    if child.returncode != 0:
        return f"kept {', '.join(forced)}: with them unset, {found[0]}"
    for v in OPENBLAS_VARS:
        os.environ.pop(v, None)  # OpenBLAS reads them when torch loads it, below
    return f"unset {', '.join(forced)}: the CPU's own kernel, products checked"


def bench(args):
    reason = choose_blas(args.blas)
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "train"))
    import torch
    from torch_reference import Transteleop, loss_fn

    version, kernel = openblas_kernel()
    print(f"blas {version} kernel {kernel} ({reason})", flush=True)
    torch.set_num_threads(args.threads)
    net = Transteleop(args.variant)
    net.train()
    opt = torch.optim.Adam(net.parameters(), lr=0.002, betas=(0.5, 0.999))
    n = args.batch
    x = torch.rand(n, 1, 96, 96) * 2 - 1
    target = torch.rand(n, 1, 96, 96) * 2 - 1
    alpha = torch.rand(n, 1, 96, 96)
    tj = torch.rand(n, 22)

    def step():
        opt.zero_grad(set_to_none=False)
        img, j = net(x)
        loss_fn(img, j, target, alpha, tj).backward()
        opt.step()

    step()  # warm-up (allocations, oneDNN primitive creation)
    faults0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    times = []
    for _ in range(args.steps):
        t0 = time.perf_counter()
        step()
        times.append(time.perf_counter() - t0)
    faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults0) // args.steps
    times.sort()
    med = times[len(times) // 2]
    print(f"torch {torch.__version__} variant {args.variant} threads {args.threads} batch {n} "
          f"median_step_s {med:.4f} img_per_s {n / med:.2f} minflt_per_step {faults}")
    return 0


def main():
    if sys.argv[1:] == ["check-blas"]:
        return check_blas()
    ap = argparse.ArgumentParser(description="bench/train's PyTorch peer (see the file's docstring)")
    ap.add_argument("--variant", default="compact", choices=["compact", "paper"])
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--blas", default="cpu", choices=["cpu", "env"],
                    help="cpu: unset OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE where the CPU's own "
                         "kernel checks out; env: keep the environment")
    return bench(ap.parse_args())


if __name__ == "__main__":
    sys.exit(main())
