#!/usr/bin/env python3
"""One forward and backward of the paper-size Transteleop in PyTorch: the reference of
tests/train/model/paper_net_torch_test.cc.

  paper_net_reference.py OUT --batch 2 --seed 0

The paper variant has about 450 M parameters (three 18432 x 8192 linear layers), too many to pass
through a file, so both sides compute the weights from their names instead (hashed_values below;
the C++ test has the same formula): uniform with standard deviation 0.02 (BN gamma: around 1),
biases 0, the STN's last bias the identity transform, as torch_reference.py's init_release but
hashed rather than drawn. BatchNorm runs in eval mode on the running statistics of a calibration
batch of 4 (tests/train/model/paper_net_torch_test.cc says why not in training mode); STN on,
dropout 0. The forward is torch_reference.py's, with its loss L_recon (keypoint-weighted L2) +
10 MSE(joints) on a batch drawn from --seed; the backward starts from random gradients d_image
and d_joints of the two outputs. --double computes in float64 (the same float32 weights and
running statistics; dumped as float32).

Writes to OUT (torch_reference.py's format): the batch (input, target_image, alpha,
target_joints), buffer:<name> for the BN running statistics, out_image, out_joints, loss,
d_image, d_joints, and per parameter: weight_sample:<name> and grad_sample:<name>, the values at
the indices sample_indices(n) (all of them for up to 65536 values), and grad_norm:<name>, the
2-norm of the whole gradient.
"""
import argparse
import os
import sys
import zlib

import torch
import torch.nn as nn

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from torch_reference import Transteleop, loss_fn, write_tensors  # noqa: E402

HALF_WIDTH = 0.034641016151377546  # 0.02 sqrt(3): uniform on [-h, h) has standard deviation 0.02
MASK = 0xFFFFFFFF
SAMPLES = 65536
PERIOD = 65521  # a prime


def hashed_values(name, n):
    """The table of parameter `name` (of n values): value i of the parameter is entry i mod PERIOD,
    entry j a 32-bit hash x of (crc32(name), j), u = x / 2^31 - 1 in [-1, 1), then u h, or 1 + u h
    for a BN gamma, in float64, rounded to float32. A table repeated rather than a hash per value:
    hashing each of 450 M values in PyTorch would cost far more than the step. Each row of an
    (out, in) weight is the table cyclically shifted by (row * in) mod PERIOD, a different shift
    for every row as PERIOD is prime. Every product of the hash stays below 2^63, so int64
    arithmetic computes it exactly."""
    seed = zlib.crc32(name.encode())
    gamma = ".bn." in name and name.endswith(".weight")
    x = torch.arange(min(n, PERIOD), dtype=torch.int64)
    x = (x * 0x9E3779B1 + seed) & MASK
    x ^= x >> 16
    x = (x * 0x7FEB352D) & MASK
    x ^= x >> 15
    x = (x * 0x2C1B3C6D) & MASK
    x ^= x >> 16
    u = x.double() * 2.0 ** -31 - 1.0
    return (u * HALF_WIDTH + 1.0 if gamma else u * HALF_WIDTH).float()


def fill_hashed(name, p):
    """p's values from hashed_values, written in place (the table broadcast over whole periods)."""
    table = hashed_values(name, p.numel())
    flat = p.view(-1)
    whole = p.numel() // PERIOD * PERIOD
    if whole:
        flat[:whole].view(-1, PERIOD).copy_(table)
    flat[whole:].copy_(table[:p.numel() - whole])


def sample_indices(n):
    """SAMPLES indices spread over 0..n-1: floor(k n / SAMPLES), or all of them."""
    if n <= SAMPLES:
        return torch.arange(n)
    return torch.arange(SAMPLES, dtype=torch.int64) * n // SAMPLES


def norm64(t, chunk=1 << 24):
    """The 2-norm of t, summed in float64 a chunk at a time (no float64 copy of t)."""
    flat = t.reshape(-1)
    return sum(flat[a:a + chunk].double().square().sum() for a in range(0, flat.numel(), chunk)).sqrt()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--batch", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--double", action="store_true", help="compute in float64 (dumped as float32)")
    args = ap.parse_args()

    nn.Linear.reset_parameters = lambda self: None  # every value is overwritten below
    net = Transteleop("paper", dropout=0.0)
    with torch.no_grad():
        for name, p in net.named_parameters():
            if name.endswith("bias"):
                p.zero_()
            else:
                fill_hashed(name, p)
        net.stn.fc3.fc.bias.copy_(torch.tensor([1.0, 0, 0, 0, 1.0, 0]))
    gen = torch.Generator().manual_seed(args.seed)
    n = args.batch
    x = torch.rand((n, 1, 96, 96), generator=gen) * 2 - 1
    target = torch.rand((n, 1, 96, 96), generator=gen) * 2 - 1
    alpha = torch.rand((n, 1, 96, 96), generator=gen)
    target_joints = torch.rand((n, 22), generator=gen)
    calib = torch.rand((4, 1, 96, 96), generator=gen) * 2 - 1
    # BN's running statistics: those of the calibration batch (momentum 1), in float32 as ours.
    bns = [m for m in net.modules() if isinstance(m, nn.modules.batchnorm._BatchNorm)]
    for m in bns:
        m.momentum = 1.0
    net.train()
    with torch.no_grad():
        net(calib)
    net.eval()
    if args.double:
        net = net.double()
        x, target, alpha, target_joints = (t.double() for t in (x, target, alpha, target_joints))
    img, joints = net(x)
    loss = loss_fn(img, joints, target, alpha, target_joints)
    # The backward from random upstream gradients (the gradient of sum(img r) + sum(joints r_j)):
    # the training loss's image gradient is small beside its joint gradient, so a wrong backward
    # of the decoder path would hardly show in the encoder's gradients.
    d_image = torch.randn(img.shape, generator=gen, dtype=torch.float32)
    d_joints = torch.randn(joints.shape, generator=gen, dtype=torch.float32)
    torch.autograd.backward([img, joints], [d_image.to(img.dtype), d_joints.to(img.dtype)])
    out = [("input", x), ("target_image", target), ("alpha", alpha), ("target_joints", target_joints),
           ("out_image", img), ("out_joints", joints), ("loss", loss.reshape(1)), ("d_image", d_image),
           ("d_joints", d_joints)]
    for name, p in net.named_parameters():
        idx = sample_indices(p.numel())
        out += [("weight_sample:" + name, p.view(-1)[idx]), ("grad_sample:" + name, p.grad.view(-1)[idx]),
                ("grad_norm:" + name, norm64(p.grad).reshape(1))]
    out += [("buffer:" + name, b) for name, b in net.named_buffers() if "running" in name]
    write_tensors(args.out, out)


if __name__ == "__main__":
    sys.exit(main())
