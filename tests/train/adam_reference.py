#!/usr/bin/env python3
"""torch.optim.Adam on given gradients: the reference of tests/train/optim/adam_torch_test.cc.

  adam_reference.py OUT --lr 0.01 --beta1 0.8 --beta2 0.95 --eps 1e-6 --weight-decay 0.05 --steps 8

Two parameters, "a" (70001 values: several of our optimizer's parallel chunks and an odd tail)
and "b" (37), start uniform in [-1, 1]. Step k's gradient of each is drawn up front, independent
of the parameters (so both implementations see the same gradients whatever they do), with
magnitudes spread over 10^-9 .. 10 (where |g| is far below eps, where eps sits decides the step)
and every 97th coordinate exactly 0 (the step is then the weight decay's alone). The learning rate
is halved before the second half of the steps (the schedule's set_lr).

Writes to OUT (torch_reference.py's format): init:<p>, grad:<p>:<k> for k = 1..steps,
param:<p>:<k> after step k, and exp_avg:<p>, exp_avg_sq:<p> after the last step.
"""
import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from torch_reference import write_tensors  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--lr", type=float, default=0.002)
    ap.add_argument("--beta1", type=float, default=0.5)
    ap.add_argument("--beta2", type=float, default=0.999)
    ap.add_argument("--eps", type=float, default=1e-8)
    ap.add_argument("--weight-decay", type=float, default=0.0)
    ap.add_argument("--steps", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    gen = torch.Generator().manual_seed(args.seed)
    sizes = {"a": 70001, "b": 37}
    params = {n: (torch.rand(s, generator=gen) * 2 - 1).requires_grad_() for n, s in sizes.items()}
    grads = {}
    for k in range(1, args.steps + 1):
        for n, s in sizes.items():
            scale = 10.0 ** (torch.rand(s, generator=gen) * 10 - 9)
            g = torch.randn(s, generator=gen) * scale
            g[::97] = 0
            grads[n, k] = g
    out = [("init:" + n, p.detach().clone()) for n, p in params.items()]
    opt = torch.optim.Adam(params.values(), lr=args.lr, betas=(args.beta1, args.beta2), eps=args.eps,
                           weight_decay=args.weight_decay)
    for k in range(1, args.steps + 1):
        if k == args.steps // 2 + 1:
            opt.param_groups[0]["lr"] = args.lr / 2
        for n, p in params.items():
            p.grad = grads[n, k].clone()
            out.append((f"grad:{n}:{k}", grads[n, k]))
        opt.step()
        out += [(f"param:{n}:{k}", p.clone()) for n, p in params.items()]
    for n, p in params.items():
        out += [("exp_avg:" + n, opt.state[p]["exp_avg"]), ("exp_avg_sq:" + n, opt.state[p]["exp_avg_sq"])]
    write_tensors(args.out, out)


if __name__ == "__main__":
    sys.exit(main())
