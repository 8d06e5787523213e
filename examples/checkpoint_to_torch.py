#!/usr/bin/env python3
"""Load the actor of a checkpoint made by `ductile train` into a PyTorch nn.Module, and check that
its actions match `ductile eval`'s to 1e-6 along the evaluation's first episode.

    PYTHONPATH=build/python python3 examples/checkpoint_to_torch.py \
        docs/results/goal_conditioned/checkpoints/sac_250k_seed_100_best.safetensors \
        --goal assets/goals/test/goal_0000.json

`ductile eval --out DIR` records the first episode step by step (DIR/trajectory.csv, with the
actions it took). This script replays that episode in the Python environment with eval's own
actions, so that both see the same observations, and compares the nn.Module's action at every step
with eval's. The tensors are stored [in, out] (docs/formats.md), so nn.Linear.weight is W.T.

The module runs in float64; ductile's network runs in float32, whose round-off grows with the
size of the sums it makes. The check is |a_torch - a_eval| <= tolerance * max(1, S), S the largest
sum of |w x| over the layers' outputs at that step (the scale a float32 error bound is relative
to); the largest absolute difference is printed too.
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

try:
    import torch
    from torch import nn
except ImportError:  # Debian: apt-get install python3-torch
    print("checkpoint_to_torch: PyTorch is not installed (Debian package python3-torch); skipped")
    sys.exit(0)

import ductile


class Actor(nn.Module):
    """The deterministic actor of DDPG, TD3 and SAC: an MLP with ReLU, then tanh of the first
    act_dim outputs (SAC's last layer also outputs log_std, unused when deterministic)."""

    def __init__(self, sizes, act_dim):
        super().__init__()
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        self.act_dim = act_dim
        # observation normalisation (a run with train.normalize_obs): y = clip((x - mean) /
        # sqrt(m2 / count + 1e-8), -10, 10), as agents/normalizer.hpp; identity otherwise
        self.register_buffer("obs_mean", torch.zeros(sizes[0]))
        self.register_buffer("obs_inv_std", torch.ones(sizes[0]))
        self.normalize = False

    def normalized(self, obs):
        if not self.normalize:
            return obs
        return torch.clamp((obs - self.obs_mean) * self.obs_inv_std, -10.0, 10.0)

    def forward(self, obs):
        h = self.normalized(obs)
        for i, layer in enumerate(self.layers):
            h = layer(h)
            if i + 1 < len(self.layers):
                h = torch.relu(h)
        return torch.tanh(h[..., : self.act_dim])

    def scale(self, obs):
        """The largest sum of |w x| + |b| of any layer's output (float32 round-off is relative to it)."""
        h, s = self.normalized(obs), 0.0
        for i, layer in enumerate(self.layers):
            s = max(s, float((h.abs() @ layer.weight.abs().T + layer.bias.abs()).max()))
            h = layer(h)
            if i + 1 < len(self.layers):
                h = torch.relu(h)
        return s

    @classmethod
    def from_checkpoint(cls, ck):
        weights = sorted(k for k in ck.tensors if k.startswith("actor.") and k.endswith(".weight"))
        sizes = [ck.tensors[weights[0]].shape[0]] + [ck.tensors[w].shape[1] for w in weights]
        actor = cls(sizes, int(ck.metadata["act_dim"]))
        with torch.no_grad():
            for i, layer in enumerate(actor.layers):
                layer.weight.copy_(torch.from_numpy(ck.tensors[f"actor.{i}.weight"].T.copy()))
                layer.bias.copy_(torch.from_numpy(ck.tensors[f"actor.{i}.bias"].copy()))
            if "obs_norm.mean" in ck.tensors:
                count = float(ck.tensors["obs_norm.count"][0])
                m2 = torch.from_numpy(ck.tensors["obs_norm.m2"].astype("float64"))
                var = m2 / count if count >= 2 else torch.ones_like(m2)
                actor.obs_mean.copy_(torch.from_numpy(ck.tensors["obs_norm.mean"].copy()))
                actor.obs_inv_std.copy_(1.0 / torch.sqrt(var + 1e-8))
                actor.normalize = True
        return actor


def find_ductile(given):
    """The executable: as given, else $DUCTILE, else `ductile` on PATH, else ../build/ductile."""
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "ductile")
    if given:
        return given if os.path.isfile(given) and os.access(given, os.X_OK) else None
    for c in (os.environ.get("DUCTILE"), shutil.which("ductile"), here):
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return None


def eval_episode(ductile_exe, checkpoint, goal, out):
    """`ductile eval`'s first episode: its actions, one row per step."""
    cmd = [ductile_exe, "eval", "--policy", checkpoint, "--out", out]
    if goal:
        cmd += ["--goal", goal]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    lines = open(os.path.join(out, "trajectory.csv")).read().splitlines()
    header = lines[0].split(",")
    cols = [header.index(c) for c in ("action", "angular_action", "stiffness_action") if c in header]
    return np.array([[float(line.split(",")[c]) for c in cols] for line in lines[1:]])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("checkpoint")
    p.add_argument("--goal", help="goal file (as `ductile eval --goal`)")
    p.add_argument("--ductile", default=None,
                   help="the ductile executable (default: $DUCTILE, else `ductile` on PATH, else this "
                        "checkout's build/ductile)")
    p.add_argument("--tolerance", type=float, default=1e-6, help="on |difference| / max(1, S)")
    args = p.parse_args()
    exe = find_ductile(args.ductile)
    if exe is None:
        p.error(f"--ductile {args.ductile}: not an executable file" if args.ductile else
                "no ductile executable: pass --ductile PATH or set $DUCTILE (scripts/bootstrap.sh builds "
                "build/ductile)")
    args.ductile = exe

    ck = ductile.load_checkpoint(args.checkpoint)
    actor = Actor.from_checkpoint(ck).double()
    with tempfile.TemporaryDirectory() as tmp:
        actions = eval_episode(args.ductile, args.checkpoint, args.goal, tmp)

    env = ck.make_env()
    # the goal checked against the run's configuration, as `ductile eval --goal` checks it
    options = {"goal": ductile.load_goal(args.goal, config_text=ck.env_config)["curvature"]} if args.goal else None
    obs, _ = env.reset(seed=1_000_000_000, options=options)  # eval's first episode seed
    worst = worst_scaled = 0.0
    for k, a in enumerate(actions):
        with torch.no_grad():
            x = torch.from_numpy(obs.astype(np.float32).astype(np.float64))  # what ductile's network sees
            mine = actor(x).numpy()
            diff = float(np.max(np.abs(mine - a)))
            worst = max(worst, diff)
            worst_scaled = max(worst_scaled, diff / max(1.0, actor.scale(x)))
        obs, _, term, trunc, _ = env.step(a.astype(np.float32))
        if term or trunc:
            break
    steps = k + 1
    ok = worst_scaled <= args.tolerance and steps == len(actions)
    print(f"{ck.algo} actor {[l.in_features for l in actor.layers] + [actor.layers[-1].out_features]}: "
          f"{steps} steps, largest |torch - ductile eval| = {worst:.3g}, relative to max(1, S) = "
          f"{worst_scaled:.3g} ({'within' if ok else 'ABOVE'} {args.tolerance:g})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
