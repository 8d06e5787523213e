#!/usr/bin/env python3
"""Soft actor-critic in PyTorch on ductile's vectorised wire environment, in one file in the
manner of CleanRL (Haarnoja et al. 2018, with the automatic temperature of the 2019 paper).

    PYTHONPATH=build/python python3 examples/sac_continuous.py --env-id WireShapeGoal-v0 \
        --num-envs 2 --total-timesteps 20000 --out runs/py_sac

The environments step in C++ on a thread pool (`ductile.make_vec`), with Gymnasium's next-step
autoreset: the step after an episode ends only resets, so its transition is not stored. The
deterministic policy is evaluated on `--eval-episodes` episodes of seeds 10^9 + e (the validation
seeds `ductile train` evaluates on), and progress.csv gets a row per evaluation.
"""

import argparse
import csv
import json
import os
import sys
import time

import numpy as np

try:
    import torch
    import torch.nn.functional as F
    from torch import nn
except ImportError:  # Debian: apt-get install python3-torch
    print("sac_continuous: PyTorch is not installed (Debian package python3-torch); skipped")
    sys.exit(0)

import ductile

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env-id", default="WireShapeGoal-v0")
    p.add_argument("--action", default="linear", choices=ductile.ACTION_MODES)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--num-envs", type=int, default=2)
    p.add_argument("--total-timesteps", type=int, default=20000, help="environment steps, all environments")
    p.add_argument("--buffer-size", type=int, default=1_000_000)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--tau", type=float, default=0.005)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--learning-starts", type=int, default=5000)
    p.add_argument("--policy-lr", type=float, default=3e-4)
    p.add_argument("--q-lr", type=float, default=1e-3)
    p.add_argument("--policy-frequency", type=int, default=2, help="critic updates per actor update")
    p.add_argument("--hidden", type=int, default=256)
    p.add_argument("--eval-every", type=int, default=5000)
    p.add_argument("--eval-episodes", type=int, default=5)
    p.add_argument("--threads", type=int, default=1, help="PyTorch threads")
    p.add_argument("--out", default=None, help="directory for progress.csv")
    return p.parse_args(argv)


def mlp(n_in, n_out, hidden):
    return nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                         nn.Linear(hidden, n_out))


class SoftQ(nn.Module):
    def __init__(self, n_obs, n_act, hidden):
        super().__init__()
        self.net = mlp(n_obs + n_act, 1, hidden)

    def forward(self, obs, act):
        return self.net(torch.cat([obs, act], 1))


class Actor(nn.Module):
    """A tanh-squashed Gaussian; the action space of the wire is [-1, 1]^d, so no rescaling."""

    def __init__(self, n_obs, n_act, hidden):
        super().__init__()
        self.net = mlp(n_obs, 2 * n_act, hidden)
        self.n_act = n_act

    def forward(self, obs):
        mean, log_std = self.net(obs).split(self.n_act, dim=1)
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (torch.tanh(log_std) + 1)
        return mean, log_std

    def sample(self, obs):
        mean, log_std = self(obs)
        normal = torch.distributions.Normal(mean, log_std.exp())
        u = normal.rsample()
        a = torch.tanh(u)
        log_prob = (normal.log_prob(u) - torch.log(1 - a.pow(2) + 1e-6)).sum(1, keepdim=True)
        return a, log_prob, torch.tanh(mean)


class Replay:
    def __init__(self, n_obs, n_act, size, rng):
        self.obs = np.zeros((size, n_obs), np.float32)
        self.next_obs = np.zeros((size, n_obs), np.float32)
        self.act = np.zeros((size, n_act), np.float32)
        self.rew = np.zeros((size, 1), np.float32)
        self.done = np.zeros((size, 1), np.float32)
        self.size, self.n, self.pos, self.rng = size, 0, 0, rng

    def add(self, obs, act, rew, next_obs, terminated):
        for i in range(len(obs)):
            j = self.pos
            self.obs[j], self.act[j], self.rew[j, 0] = obs[i], act[i], rew[i]
            self.next_obs[j], self.done[j, 0] = next_obs[i], terminated[i]
            self.pos = (self.pos + 1) % self.size
            self.n = min(self.n + 1, self.size)

    def sample(self, batch):
        idx = self.rng.integers(0, self.n, size=batch)
        return [torch.from_numpy(x[idx]) for x in (self.obs, self.act, self.rew, self.next_obs, self.done)]


def evaluate(actor, env_id, action, episodes):
    """Deterministic episodes of seeds 10^9 + e; returns the mean return and the success rate."""
    env = ductile.make(env_id, action=action)
    returns, successes = [], 0
    for e in range(episodes):
        obs, _ = env.reset(seed=1_000_000_000 + e)
        ret, done, since = 0.0, False, None
        while not done:
            with torch.no_grad():
                _, _, a = actor.sample(torch.as_tensor(obs, dtype=torch.float32)[None])
            obs, r, term, trunc, info = env.step(a[0].numpy())
            ret += r
            done = term or trunc
            since = (since if since is not None else True) if info["is_success"] else None
        returns.append(ret)
        successes += since is not None
    env.close()
    return float(np.mean(returns)), successes / episodes


def main(argv=None):
    args = parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    envs = ductile.make_vec(args.env_id, num_envs=args.num_envs, action=args.action)
    n_obs, n_act = envs.single_observation_space.shape[0], envs.single_action_space.shape[0]

    actor = Actor(n_obs, n_act, args.hidden)
    q1, q2 = SoftQ(n_obs, n_act, args.hidden), SoftQ(n_obs, n_act, args.hidden)
    q1_t, q2_t = SoftQ(n_obs, n_act, args.hidden), SoftQ(n_obs, n_act, args.hidden)
    q1_t.load_state_dict(q1.state_dict())
    q2_t.load_state_dict(q2.state_dict())
    q_opt = torch.optim.Adam(list(q1.parameters()) + list(q2.parameters()), lr=args.q_lr)
    pi_opt = torch.optim.Adam(actor.parameters(), lr=args.policy_lr)
    target_entropy = -float(n_act)
    log_alpha = torch.zeros(1, requires_grad=True)
    a_opt = torch.optim.Adam([log_alpha], lr=args.q_lr)
    rb = Replay(n_obs, n_act, min(args.buffer_size, args.total_timesteps), rng)

    rows, start = [], time.time()
    obs, _ = envs.reset(seed=args.seed)
    resetting = np.zeros(args.num_envs, bool)  # next-step autoreset: these envs only reset this step
    steps, updates, next_eval = 0, 0, args.eval_every
    while steps < args.total_timesteps:
        if steps < args.learning_starts:
            act = rng.uniform(-1, 1, size=(args.num_envs, n_act)).astype(np.float32)
        else:
            with torch.no_grad():
                act = actor.sample(torch.as_tensor(obs, dtype=torch.float32))[0].numpy()
        next_obs, rew, term, trunc, _ = envs.step(act)
        keep = ~resetting
        rb.add(obs[keep], act[keep], rew[keep], next_obs[keep], term[keep])
        resetting = term | trunc
        obs = next_obs
        steps += args.num_envs

        if steps >= args.learning_starts:
            for _ in range(args.num_envs):  # one update per environment step
                o, a, r, o2, d = rb.sample(args.batch_size)
                alpha = log_alpha.exp().detach()
                with torch.no_grad():
                    a2, logp2, _ = actor.sample(o2)
                    q_next = torch.min(q1_t(o2, a2), q2_t(o2, a2)) - alpha * logp2
                    y = r + args.gamma * (1 - d) * q_next
                q_loss = F.mse_loss(q1(o, a), y) + F.mse_loss(q2(o, a), y)
                q_opt.zero_grad()
                q_loss.backward()
                q_opt.step()
                updates += 1
                if updates % args.policy_frequency == 0:
                    for _ in range(args.policy_frequency):  # delayed, as many times (CleanRL's TD3 trick)
                        pa, logp, _ = actor.sample(o)
                        pi_loss = (alpha * logp - torch.min(q1(o, pa), q2(o, pa))).mean()
                        pi_opt.zero_grad()
                        pi_loss.backward()
                        pi_opt.step()
                        with torch.no_grad():
                            _, logp, _ = actor.sample(o)
                        a_loss = (-log_alpha.exp() * (logp + target_entropy)).mean()
                        a_opt.zero_grad()
                        a_loss.backward()
                        a_opt.step()
                        alpha = log_alpha.exp().detach()
                with torch.no_grad():
                    for net, tgt in ((q1, q1_t), (q2, q2_t)):
                        for p, tp in zip(net.parameters(), tgt.parameters()):
                            tp.mul_(1 - args.tau).add_(args.tau * p)

        if steps >= next_eval or steps >= args.total_timesteps:
            next_eval += args.eval_every
            ret, success = evaluate(actor, args.env_id, args.action, args.eval_episodes)
            wall = time.time() - start
            rows.append({"env_steps": steps, "wall_time_s": round(wall, 2), "eval_return_mean": ret,
                         "success_rate": success, "alpha": float(log_alpha.exp())})
            print(f"step {steps}  eval return {ret:.2f}  success rate {success:.2f}  "
                  f"alpha {float(log_alpha.exp()):.4f}  {steps / wall:.0f} steps/s", flush=True)
    envs.close()
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "args.json"), "w") as f:
            json.dump(vars(args), f, indent=2)
        with open(os.path.join(args.out, "progress.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return rows


if __name__ == "__main__":
    main()
