#!/usr/bin/env python3
"""PyTorch's side of `ductile bench agents`: the same updates of DDPG, TD3 and SAC on the same
sizes (observation 15, action 1; DDPG and TD3 400x300 with batch 100, SAC 256x256 with batch 256;
the small configuration 64x64 with batch 100 on Pendulum's sizes, observation 3), on random
minibatches, one thread. Prints updates per second as JSON, with the OpenBLAS kernel in use.

Run it through bench/compare_agents.py, which interleaves it with ductile and clears
OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE for this process only."""

import argparse
import ctypes
import ctypes.util
import json
import sys
import time


def openblas_core():
    for name in ("openblas", "openblas64", "openblasp-r0.3.21"):
        path = ctypes.util.find_library(name)
        if not path:
            continue
        try:
            lib = ctypes.CDLL(path)
            lib.openblas_get_corename.restype = ctypes.c_char_p
            return lib.openblas_get_corename().decode()
        except (OSError, AttributeError):
            continue
    return "unknown (no libopenblas found)"


def mlp(nn, sizes, out_act=None):
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    if out_act is not None:
        layers.append(out_act)
    return nn.Sequential(*layers)


def make_update(torch, algo, obs, act, hidden, batch):
    """One update of `algo` as CleanRL writes it, on a fixed random minibatch."""
    nn = torch.nn
    import copy

    s = torch.randn(batch, obs)
    a = torch.rand(batch, act) * 2 - 1
    r = torch.randn(batch, 1)
    s2 = torch.randn(batch, obs)
    d = torch.zeros(batch, 1)
    gamma = 0.99
    if algo == "sac":
        actor = mlp(nn, [obs, hidden, hidden, 2 * act])
        q = [mlp(nn, [obs + act, hidden, hidden, 1]) for _ in range(2)]
        qt = [copy.deepcopy(n) for n in q]
        log_alpha = torch.zeros(1, requires_grad=True)
        qopt = torch.optim.Adam(list(q[0].parameters()) + list(q[1].parameters()), lr=3e-4)
        aopt = torch.optim.Adam(actor.parameters(), lr=3e-4)
        alopt = torch.optim.Adam([log_alpha], lr=3e-4)

        def sample(x):
            out = actor(x)
            mean, log_std = out[:, :act], out[:, act:].clamp(-20, 2)
            std = log_std.exp()
            u = mean + std * torch.randn_like(mean)
            y = torch.tanh(u)
            logp = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.9189385332).sum(1, keepdim=True)
            logp = logp - torch.log(1 - y.pow(2) + 1e-6).sum(1, keepdim=True)
            return y, logp

        def update():
            alpha = log_alpha.exp().detach()
            with torch.no_grad():
                a2, logp2 = sample(s2)
                x2 = torch.cat([s2, a2], 1)
                y = r + gamma * (1 - d) * (torch.min(qt[0](x2), qt[1](x2)) - alpha * logp2)
            x = torch.cat([s, a], 1)
            loss = ((q[0](x) - y) ** 2).mean() + ((q[1](x) - y) ** 2).mean()
            qopt.zero_grad()
            loss.backward()
            qopt.step()
            pa, logp = sample(s)
            xa = torch.cat([s, pa], 1)
            aloss = (alpha * logp - torch.min(q[0](xa), q[1](xa))).mean()
            aopt.zero_grad()
            aloss.backward()
            aopt.step()
            alloss = -(log_alpha.exp() * (logp.detach() - act)).mean()
            alopt.zero_grad()
            alloss.backward()
            alopt.step()
            with torch.no_grad():
                for n, t in zip(q, qt):
                    for p, pt in zip(n.parameters(), t.parameters()):
                        pt.mul_(0.995).add_(0.005 * p)

        return update
    twin = algo == "td3"
    actor = mlp(nn, [obs, hidden, hidden // 4 * 3 if hidden == 400 else hidden, act], nn.Tanh())
    q = [mlp(nn, [obs + act, hidden, hidden // 4 * 3 if hidden == 400 else hidden, 1]) for _ in range(2 if twin else 1)]
    at, qt = copy.deepcopy(actor), [copy.deepcopy(n) for n in q]
    qopt = torch.optim.Adam([p for n in q for p in n.parameters()], lr=1e-3)
    aopt = torch.optim.Adam(actor.parameters(), lr=1e-3)
    tau, delay = (0.005, 2) if twin else (0.01, 1)
    count = [0]

    def update():
        with torch.no_grad():
            a2 = at(s2)
            if twin:
                a2 = (a2 + (torch.randn_like(a2) * 0.2).clamp(-0.5, 0.5)).clamp(-1, 1)
            x2 = torch.cat([s2, a2], 1)
            qn = torch.min(qt[0](x2), qt[1](x2)) if twin else qt[0](x2)
            y = r + gamma * (1 - d) * qn
        x = torch.cat([s, a], 1)
        loss = sum(((n(x) - y) ** 2).mean() for n in q)
        qopt.zero_grad()
        loss.backward()
        qopt.step()
        count[0] += 1
        if count[0] % delay == 0:
            aloss = -q[0](torch.cat([s, actor(s)], 1)).mean()
            aopt.zero_grad()
            aloss.backward()
            aopt.step()
            with torch.no_grad():
                for n, t in [(actor, at)] + list(zip(q, qt)):
                    for p, pt in zip(n.parameters(), t.parameters()):
                        pt.mul_(1 - tau).add_(tau * p)

    return update


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    try:
        import torch
    except ImportError:
        print(json.dumps({"error": "PyTorch is not installed (Debian: apt-get install python3-torch)"}))
        return 0
    torch.set_num_threads(1)
    torch.manual_seed(0)
    sizes = {
        "default": {"ddpg": (15, 1, 400, 100), "td3": (15, 1, 400, 100), "sac": (15, 1, 256, 256)},
        "small": {"ddpg": (3, 1, 64, 100), "td3": (3, 1, 64, 100), "sac": (3, 1, 64, 100)},
    }
    out = {"torch": torch.__version__, "threads": torch.get_num_threads(), "openblas_core": openblas_core()}
    for config, algos in sizes.items():
        for algo, (obs, act, hidden, batch) in algos.items():
            update = make_update(torch, algo, obs, act, hidden, batch)
            for _ in range(20):
                update()
            n, t0 = 0, time.perf_counter()
            while time.perf_counter() - t0 < args.seconds:
                update()
                n += 1
            out.setdefault(config, {})[algo] = n / (time.perf_counter() - t0)
    print(json.dumps(out, indent=2) if args.json else out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
