#!/usr/bin/env python3
"""bench/infer's PyTorch peer: single-frame latency of the Transteleop inference path (STN +
encoder + embedding + joint module, no decoder) of tests/train/torch_reference.py, in eval mode,
run the way PyTorch's users run inference on a CPU.

  torch_infer_peer.py --variant compact --threads 1 --frames 200 --warmup 20 --input X.f32
      X.f32: the (1, 1, 96, 96) input as raw little-endian float32 (all three runtimes of the
      bench get the same tensor). Times each way of running the path below on N frames after the
      warm-up, one frame at a time, and prints
        blas OpenBLAS 0.3.21 kernel Cooperlake (...)
        mode eager-bn median_ms 24.10 p99_ms 26.00
        ...
        best folded median_ms 23.60 p99_ms 25.10 torch 1.13.1
  torch_infer_peer.py check
      exits 0 when torch loads (the bench asks before it starts), else names what is missing.

The ways (all under torch.inference_mode, batch 1, the same weights):
  eager-bn   eval-mode BatchNorm, as the trained model is;
  folded     BatchNorm folded into the conv / linear before it (torch.nn.utils.fusion);
  jit        folded, traced, frozen and torch.jit.optimize_for_inference'd (oneDNN layouts and
             fusions);
  folded-cl  folded, weights and input channels_last.
The best median is the peer's figure; the bench prints which way it was.
The process tuning is the bench's (bench/infer.cc sets the thread counts and glibc's malloc
tunables in the environment, as bench/train does for bench/torch_peer.py); the OpenBLAS choice is
torch_peer.py's (OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE unset where the CPU's own kernel checks
out).
"""
import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def check():
    try:
        import torch  # noqa: F401
        import numpy  # noqa: F401
    except ImportError as e:
        print(f"torch_infer_peer: {e} in {sys.executable}: the peer needs Debian's python3-torch "
              f"(scripts/setup.sh installs it) under /usr/bin/python3", file=sys.stderr)
        return 2
    return 0


def build(variant):
    """The generator of torch_reference.py with the release init and BatchNorm running statistics
    of a few training-mode batches (so eval-mode activations are of a trained model's scale),
    decoder dropped, in eval mode."""
    import torch
    from torch_reference import Transteleop, init_release

    gen = torch.Generator().manual_seed(1)
    net = Transteleop(variant)
    del net.dec
    init_release(net, gen)
    net.train()
    with torch.no_grad():
        for _ in range(3):
            x = torch.rand((2, 1, 96, 96), generator=gen) * 2 - 1
            joint_path(net, x)
    net.eval()
    return net


def joint_path(net, x):
    x = net.stn(x)
    for name in ["conv0", "conv1", "conv2", "conv3", "conv4", "res0", "res1", "res2"]:
        x = getattr(net.enc, name)(x)
    z_r = net.emb.r(net.emb.pose(x.flatten(1)))
    return net.joint.fc2(net.joint.fc1(net.joint.fc0(z_r)))


def fold_batch_norm(net):
    """Folds every eval-mode BatchNorm into the layer before it, in place."""
    import torch.nn as nn
    from torch.nn.utils.fusion import fuse_conv_bn_eval, fuse_linear_bn_eval

    for m in net.modules():
        if getattr(m, "bn", None) is None:
            continue
        if isinstance(getattr(m, "conv", None), nn.Conv2d):
            m.conv = fuse_conv_bn_eval(m.conv, m.bn)
        elif isinstance(getattr(m, "fc", None), nn.Linear):
            m.fc = fuse_linear_bn_eval(m.fc, m.bn)
        else:
            continue
        m.bn = None


def time_frames(fn, x, warmup, frames):
    import torch

    with torch.inference_mode():
        for _ in range(warmup):
            fn(x)
        times = []
        for _ in range(frames):
            t0 = time.perf_counter()
            y = fn(x)
            times.append(time.perf_counter() - t0)
    if not bool(torch.isfinite(y).all()):
        raise RuntimeError("the joints are not finite")
    times.sort()
    p99 = times[min(len(times) - 1, max(0, -(-99 * len(times) // 100) - 1))]  # nearest rank
    return times[len(times) // 2] * 1e3, p99 * 1e3


def bench(args):
    sys.path.insert(0, HERE)
    sys.path.insert(0, os.path.join(HERE, "..", "tests", "train"))
    from torch_peer import choose_blas, openblas_kernel

    reason = choose_blas("cpu")  # before torch loads OpenBLAS
    import numpy as np
    import torch

    version, kernel = openblas_kernel()
    print(f"blas {version} kernel {kernel} ({reason})", flush=True)
    torch.set_num_threads(args.threads)
    x = torch.from_numpy(np.fromfile(args.input, dtype="<f4").copy())
    if x.numel() != 96 * 96:
        raise SystemExit(f"torch_infer_peer: '{args.input}' holds {x.numel()} floats, expected 96*96")
    x = x.reshape(1, 1, 96, 96)
    net = build(args.variant)
    results = []

    def run(name, fn, inp):
        med, p99 = time_frames(fn, inp, args.warmup, args.frames)
        results.append((med, p99, name))
        print(f"mode {name} median_ms {med:.3f} p99_ms {p99:.3f}", flush=True)

    run("eager-bn", lambda t: joint_path(net, t), x)
    fold_batch_norm(net)
    run("folded", lambda t: joint_path(net, t), x)

    class Path(torch.nn.Module):
        def __init__(self, net):
            super().__init__()
            self.net = net

        def forward(self, t):
            return joint_path(self.net, t)

    with torch.no_grad():
        traced = torch.jit.trace(Path(net).eval(), x, check_trace=False)
        frozen = torch.jit.optimize_for_inference(torch.jit.freeze(traced))
    run("jit", frozen, x)
    del traced, frozen
    net = net.to(memory_format=torch.channels_last)
    run("folded-cl", lambda t: joint_path(net, t), x.contiguous(memory_format=torch.channels_last))
    med, p99, name = min(results)
    print(f"best {name} median_ms {med:.3f} p99_ms {p99:.3f} torch {torch.__version__}")
    return 0


def main():
    if sys.argv[1:] == ["check"]:
        return check()
    ap = argparse.ArgumentParser(description="bench/infer's PyTorch peer (see the file's docstring)")
    ap.add_argument("--variant", default="compact", choices=["compact", "paper"])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--input", required=True)
    args = ap.parse_args()
    if check() != 0:
        return 2
    return bench(args)


if __name__ == "__main__":
    sys.exit(main())
