#!/usr/bin/env python3
"""One GANteleop training step in PyTorch: the reference of
tests/train/model/ganteleop_torch_test.cc (train/model/ganteleop_model.h describes the step).

  ganteleop_reference.py OUT --batch 2 --seed 0 [--conditional] [--double]
                         [--recon-weight 150 --joint-weight 10 --gan-weight 1]

G is torch_reference.py's compact Transteleop (STN on, dropout 0), D pix2pix's PatchGAN
(ndf 32, 2 layers) on the robot image, or on (human, robot image) with --conditional; both in
training mode, initialised as docs/paper_facts.md 1, D updated by Adam(2e-4, (0.5, 0.999)). The step:
  fake, joints = G(x)
  L_D = 0.5 (BCE(D(real), 1) + BCE(D(fake.detach()), 0));  D's gradients;  D's Adam step
  L_G = w_recon mean(alpha |fake - real|) + w_joint MSE(joints, target) + w_gan BCE(D(fake), 1)
        through the updated D;  G's gradients
--double computes in float64 (dumped as float32). Writes to OUT (torch_reference.py's format):
param:/buffer: (gen.* and disc.*) before the step, the batch (input, robot, alpha, joints),
loss:<term> for total, recon, joint, gan, d_real, d_fake, grad:disc.* at D's step, grad:gen.*
at G's step, and buffer_after:* after the step.
"""
import argparse
import os
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from torch_reference import ConvBlock, Transteleop, init_normal, init_release, lrelu, write_tensors  # noqa: E402


class PatchDiscriminator(nn.Module):
    """pix2pix's NLayerDiscriminator: Conv4 s2 (bias) LReLU, (layers - 1) x Conv4 s2 BN LReLU,
    Conv4 s1 BN LReLU, Conv4 s1 -> 1 logit per patch (bias); children layer0, layer1, ..."""

    def __init__(self, cin, ndf=32, layers=2):
        super().__init__()
        units = [ConvBlock(0, cin, ndf, 4, 2, 1, True, False, lrelu)]
        ch = ndf
        for k in range(1, layers):
            units.append(ConvBlock(0, ch, min(2 ** k, 8) * ndf, 4, 2, 1, False, True, lrelu))
            ch = min(2 ** k, 8) * ndf
        units.append(ConvBlock(0, ch, min(2 ** layers, 8) * ndf, 4, 1, 1, False, True, lrelu))
        units.append(ConvBlock(0, min(2 ** layers, 8) * ndf, 1, 4, 1, 1, True, False, None))
        for i, u in enumerate(units):
            setattr(self, f"layer{i}", u)
        self.count = len(units)

    def forward(self, x):
        for i in range(self.count):
            x = getattr(self, f"layer{i}")(x)
        return x


def named(prefix, pairs):
    """Copies: D's parameters change in its step before the file is written."""
    return [(prefix + n, t.detach().clone()) for n, t in pairs]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--batch", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--conditional", action="store_true")
    ap.add_argument("--double", action="store_true")
    ap.add_argument("--recon-weight", type=float, default=150)
    ap.add_argument("--joint-weight", type=float, default=10)
    ap.add_argument("--gan-weight", type=float, default=1)
    args = ap.parse_args()

    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    G = Transteleop("compact", dropout=0.0)
    init_release(G, gen)
    D = PatchDiscriminator(2 if args.conditional else 1)
    init_normal(D, gen)
    n = args.batch
    x = torch.rand((n, 1, 96, 96), generator=gen) * 2 - 1
    real = torch.rand((n, 1, 96, 96), generator=gen) * 2 - 1
    alpha = torch.rand((n, 1, 96, 96), generator=gen)
    target_joints = torch.rand((n, 22), generator=gen)
    if args.double:
        G, D = G.double(), D.double()
        x, real, alpha, target_joints = (t.double() for t in (x, real, alpha, target_joints))
    G.train()
    D.train()
    d_opt = torch.optim.Adam(D.parameters(), lr=2e-4, betas=(0.5, 0.999))

    def running(net):
        return [(n, b) for n, b in net.named_buffers() if "running" in n]

    out = named("param:gen.", G.named_parameters()) + named("param:disc.", D.named_parameters())
    out += named("buffer:gen.", running(G)) + named("buffer:disc.", running(D))
    out += [("input", x), ("robot", real), ("alpha", alpha), ("joints", target_joints)]

    def d_input(y):
        return torch.cat([x, y], 1) if args.conditional else y

    fake, joints = G(x)
    real_logits = D(d_input(real))
    d_real = F.binary_cross_entropy_with_logits(real_logits, torch.ones_like(real_logits))
    fake_logits = D(d_input(fake.detach()))
    d_fake = F.binary_cross_entropy_with_logits(fake_logits, torch.zeros_like(fake_logits))
    (0.5 * (d_real + d_fake)).backward()
    out += [("grad:disc." + n, p.grad.clone()) for n, p in D.named_parameters()]
    d_opt.step()

    gan_logits = D(d_input(fake))
    gan = F.binary_cross_entropy_with_logits(gan_logits, torch.ones_like(gan_logits))
    recon = (alpha * (fake - real).abs()).mean()
    joint = F.mse_loss(joints, target_joints)
    total = args.recon_weight * recon + args.joint_weight * joint + args.gan_weight * gan
    total.backward()
    out += [("grad:gen." + n, p.grad) for n, p in G.named_parameters()]
    for name, v in [("total", total), ("recon", recon), ("joint", joint), ("gan", gan), ("d_real", d_real),
                    ("d_fake", d_fake)]:
        out.append(("loss:" + name, v.reshape(1)))
    out += named("buffer_after:gen.", running(G)) + named("buffer_after:disc.", running(D))
    write_tensors(args.out, out)


if __name__ == "__main__":
    sys.exit(main())
