#!/usr/bin/env python3
"""Independent PyTorch implementation of the Transteleop generator (docs/paper_facts.md section 1),
used to check the hand-written C++ backward; bench/torch_peer.py times its train step.

  torch_reference.py dump OUT --variant compact --batch 2 --seed 0
      builds the network (STN on, dropout 0 so the run is deterministic, train-mode BN),
      runs one forward/backward of L = L_recon (keypoint-weighted L2) + 10 * MSE(joints) and
      writes weights, BN buffers before/after, the batch, the outputs, the loss and every
      parameter gradient to OUT (format below).

OUT format (little-endian): b"TTT1", u32 count, then per tensor: u32 name length, name bytes,
u32 rank, u32 dims[rank], float32 values.
"""
import argparse
import struct
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F


class ConvBlock(nn.Module):
    def __init__(self, reflect_pad, cin, cout, k, stride, pad, bias, bn, act):
        super().__init__()
        self.pad = nn.ReflectionPad2d(reflect_pad) if reflect_pad else None
        self.conv = nn.Conv2d(cin, cout, k, stride, pad, bias=bias)
        self.bn = nn.BatchNorm2d(cout) if bn else None
        self.act = act

    def forward(self, x):
        if self.pad is not None:
            x = self.pad(x)
        x = self.conv(x)
        if self.bn is not None:
            x = self.bn(x)
        return self.act(x) if self.act else x


class DeconvBlock(nn.Module):
    def __init__(self, cin, cout):
        super().__init__()
        self.deconv = nn.ConvTranspose2d(cin, cout, 3, 2, 1, output_padding=1, bias=False)
        self.bn = nn.BatchNorm2d(cout)

    def forward(self, x):
        return F.relu(self.bn(self.deconv(x)))


class LinearBlock(nn.Module):
    def __init__(self, cin, cout, bn, act):
        super().__init__()
        self.fc = nn.Linear(cin, cout)
        self.bn = nn.BatchNorm1d(cout) if bn else None
        self.act = act

    def forward(self, x):
        x = self.fc(x)
        if self.bn is not None:
            x = self.bn(x)
        return self.act(x) if self.act else x


def lrelu(x):
    return F.leaky_relu(x, 0.2)


class ResidualBlock(nn.Module):
    def __init__(self, c, p):
        super().__init__()
        self.branch1 = ConvBlock(1, c, c, 3, 1, 0, False, True, F.relu)
        self.dropout = nn.Dropout(p)
        self.branch2 = ConvBlock(1, c, c, 3, 1, 0, False, True, None)

    def forward(self, x):
        return x + self.branch2(self.dropout(self.branch1(x)))


class Stn(nn.Module):
    def __init__(self, s):
        super().__init__()
        self.loc1 = nn.Conv2d(1, 8, 7)
        self.loc2 = nn.Conv2d(8, 10, 5)
        b = ((s - 6) // 2 - 4) // 2
        self.fc1 = LinearBlock(10 * b * b, 256, False, F.relu)
        self.fc2 = LinearBlock(256, 32, False, F.relu)
        self.fc3 = LinearBlock(32, 6, False, None)

    def forward(self, x):
        h = F.relu(F.max_pool2d(self.loc1(x), 2))
        h = F.relu(F.max_pool2d(self.loc2(h), 2))
        theta = self.fc3(self.fc2(self.fc1(h.flatten(1)))).view(-1, 2, 3)
        grid = F.affine_grid(theta, list(x.size()), align_corners=False)
        return F.grid_sample(x, grid, mode="bilinear", padding_mode="zeros", align_corners=False)


class Named(nn.Module):
    """A container whose children are named as given (enc.conv0, dec.up1, ...)."""

    def __init__(self, **children):
        super().__init__()
        for k, v in children.items():
            setattr(self, k, v)


class Transteleop(nn.Module):
    def __init__(self, variant="compact", s=96, joints=22, dropout=0.5):
        super().__init__()
        self.variant = variant
        m = s // 16
        flat = 512 * m * m
        self.m = m
        self.stn = Stn(s)
        enc = {"conv0": ConvBlock(3, 1, 32, 7, 1, 0, False, True, lrelu)}
        ch = 32
        for i in range(4):
            enc[f"conv{i + 1}"] = ConvBlock(0, ch, ch * 2, 3, 2, 1, False, True, lrelu)
            ch *= 2
        for i in range(3):
            enc[f"res{i}"] = ResidualBlock(512, dropout)
        self.enc = Named(**enc)
        paper = variant == "paper"
        pose, zr, j1 = (8192, flat, 8192) if paper else (512, 512, 512)
        self.emb = Named(pose=LinearBlock(flat, pose, True, lrelu), r=LinearBlock(pose, zr, True, F.relu))
        self.joint = Named(fc0=LinearBlock(zr, j1, True, F.relu), fc1=LinearBlock(j1, 128, True, F.relu),
                           fc2=LinearBlock(128, joints, False, None))
        dec = {}
        if not paper:
            dec["fc"] = LinearBlock(zr, flat, True, F.relu)
        ch = 512
        for i in range(4):
            dec[f"up{i}"] = DeconvBlock(ch, ch // 2)
            ch //= 2
        dec["out"] = ConvBlock(3, 32, 1, 7, 1, 0, True, False, torch.tanh)
        self.dec = Named(**dec)

    def forward(self, x):
        x = self.stn(x)
        e = self.enc
        for name in ["conv0", "conv1", "conv2", "conv3", "conv4", "res0", "res1", "res2"]:
            x = getattr(e, name)(x)
        z_r = self.emb.r(self.emb.pose(x.flatten(1)))
        j = self.joint.fc2(self.joint.fc1(self.joint.fc0(z_r)))
        d = self.dec.fc(z_r) if hasattr(self.dec, "fc") else z_r
        y = d.view(-1, 512, self.m, self.m)
        for i in range(4):
            y = getattr(self.dec, f"up{i}")(y)
        return self.dec.out(y), j


def init_normal(net, gen):
    """docs/paper_facts.md 1: weights N(0, 0.02), biases 0, BN gamma N(1, 0.02)."""
    with torch.no_grad():
        for name, p in net.named_parameters():
            if name.endswith("bias"):
                p.zero_()
            elif ".bn." in name or name.startswith("bn."):
                p.copy_(torch.randn(p.shape, generator=gen) * 0.02 + 1)
            else:
                p.copy_(torch.randn(p.shape, generator=gen) * 0.02)


def init_release(net, gen):
    """init_normal; the STN's last FC gets small random weights around the identity (not exactly
    identity: sampling exactly at pixel centres would sit on the bilinear kink, where two
    implementations may pick sides)."""
    init_normal(net, gen)
    with torch.no_grad():
        net.stn.fc3.fc.bias.copy_(torch.tensor([1.0, 0, 0, 0, 1.0, 0]))


def write_tensors(path, tensors):
    with open(path, "wb") as f:
        f.write(b"TTT1")
        f.write(struct.pack("<I", len(tensors)))
        for name, t in tensors:
            t = t.detach().contiguous().float().cpu()
            nb = name.encode()
            f.write(struct.pack("<I", len(nb)))
            f.write(nb)
            f.write(struct.pack("<I", t.dim()))
            f.write(struct.pack(f"<{t.dim()}I", *t.shape))
            f.write(t.numpy().tobytes())


def loss_fn(img, joints, target_img, alpha, target_joints):
    recon = (alpha * (img - target_img) ** 2).mean()
    return recon + 10.0 * F.mse_loss(joints, target_joints)


def dump(args):
    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    net = Transteleop(args.variant, dropout=0.0)
    init_release(net, gen)
    if args.double:  # the same weights in float64: a reference nearer the exact gradients
        net = net.double()
    net.train()
    n = args.batch
    x = torch.rand((n, 1, 96, 96), generator=gen) * 2 - 1
    target = torch.rand((n, 1, 96, 96), generator=gen) * 2 - 1
    if args.eval:
        # Eval-mode BN with realistic running statistics: those of another batch (momentum 1).
        calib = torch.rand((4, 1, 96, 96), generator=gen) * 2 - 1
        bns = [m for m in net.modules() if isinstance(m, nn.modules.batchnorm._BatchNorm)]
        for m in bns:
            m.momentum = 1.0
        with torch.no_grad():
            net(calib.double() if args.double else calib)
        for m in bns:
            m.momentum = 0.1
        net.eval()
    alpha = torch.rand((n, 1, 96, 96), generator=gen)
    target_joints = torch.rand((n, 22), generator=gen)
    if args.double:
        x, target, alpha, target_joints = (t.double() for t in (x, target, alpha, target_joints))
    out = []
    for name, p in net.named_parameters():
        out.append(("param:" + name, p))
    for name, b in net.named_buffers():
        if "running" in name:
            out.append(("buffer:" + name, b.clone()))
    img, joints = net(x)
    loss = loss_fn(img, joints, target, alpha, target_joints)
    loss.backward()
    out += [("input", x), ("target_image", target), ("alpha", alpha), ("target_joints", target_joints),
            ("out_image", img), ("out_joints", joints), ("loss", loss.reshape(1))]
    for name, p in net.named_parameters():
        out.append(("grad:" + name, p.grad))
    for name, b in net.named_buffers():
        if "running" in name:
            out.append(("buffer_after:" + name, b))
    write_tensors(args.out, out)
    print(f"wrote {len(out)} tensors, loss {loss.item():.6f}")


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("dump")
    d.add_argument("out")
    d.add_argument("--variant", default="compact")
    d.add_argument("--batch", type=int, default=2)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--eval", action="store_true", help="BN in eval mode (running statistics)")
    d.add_argument("--double", action="store_true", help="compute in float64 (dumped as float32)")
    args = ap.parse_args()
    dump(args)


if __name__ == "__main__":
    sys.exit(main())
