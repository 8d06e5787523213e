"""`python3 -m ductile.bench`: the cost of Python around the C++ step, and the vector
environment's scaling over cores.

1. One environment: the same actions from the same start, stepped by a Python loop calling
   env.step() and by the C++ loop of the compiled module (no Python between steps). The overhead
   is the Python loop's time per step over the C++ loop's, minus one.
2. make_vec(num_envs=2) against one environment, both from Python: environment steps per second.
   As a control for what the machine gives two parallel loops, two environments also run their
   C++ loops at the same time on two Python threads (the loop releases the GIL), without the
   vector's pool: on a virtual machine two busy cores can be slower than one busy core.

Each figure is the best of --repeats interleaved runs (this machine's timings vary from run to
run); the task is the paper's (WireShape-v0) with uniform random actions of a fixed seed.
"""

import argparse
import json
import os
import threading
import time

import numpy as np

import ductile


def python_loop(env, actions):
    env.reset(seed=0)
    t = time.perf_counter()
    total = 0.0
    for a in actions:
        _, r, term, trunc, _ = env.step(a)
        total += r
        if term or trunc:
            break
    return time.perf_counter() - t, total


def cpp_loop(env, actions):
    env.reset(seed=0)
    t = time.perf_counter()
    n, total = env.unwrapped._core.step_loop(actions.astype(np.float64))
    assert n == len(actions)
    return time.perf_counter() - t, total


def parallel_cpp_loops(envs, actions):
    """Both environments' C++ loops at once, one per thread; the wall time of the pair."""
    for e in envs:
        e.reset(seed=0)
    a = actions.astype(np.float64)
    threads = [threading.Thread(target=e.unwrapped._core.step_loop, args=(a,)) for e in envs]
    t = time.perf_counter()
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return time.perf_counter() - t


def vector_loop(vec, actions):
    vec.reset(seed=0)
    t = time.perf_counter()
    for a in actions:
        vec.step(a)
    return time.perf_counter() - t


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m ductile.bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--task", default="WireShape-v0")
    p.add_argument("--steps", type=int, default=1000, help="steps per run (the paper task's episode)")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = p.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        p.error("--steps and --repeats must be positive")

    env = ductile.make(args.task, config={"task.episode_steps": args.steps})
    vec = ductile.make_vec(args.task, num_envs=2, config={"task.episode_steps": args.steps})
    rng = np.random.default_rng(0)
    d = env.action_space.shape[0]
    actions = rng.uniform(-1, 1, size=(args.steps, d)).astype(np.float32)
    vec_actions = np.stack([actions, actions], axis=1)  # each environment does the single one's work
    pair = [ductile.make(args.task, config={"task.episode_steps": args.steps}) for _ in range(2)]
    py_t, cpp_t, vec_t, pair_t = [], [], [], []
    for _ in range(args.repeats):
        pair_t.append(parallel_cpp_loops(pair, actions))
        tp, rp = python_loop(env, actions)
        tc, rc = cpp_loop(env, actions)
        if rp != rc:
            raise SystemExit(f"the two loops disagree: return {rp} from Python, {rc} from C++")
        py_t.append(tp)
        cpp_t.append(tc)
        vec_t.append(vector_loop(vec, vec_actions))
    n = args.steps
    res = {
        "task": args.task,
        "steps": n,
        "repeats": args.repeats,
        "cpp_step_us": 1e6 * min(cpp_t) / n,
        "python_step_us": 1e6 * min(py_t) / n,
        "python_overhead": min(py_t) / min(cpp_t) - 1,
        "single_steps_per_s": n / min(py_t),
        "vector2_steps_per_s": 2 * n / min(vec_t),
        "vector2_threads": vec.num_threads,
        "cores": os.cpu_count(),
    }
    res["vector2_speedup"] = res["vector2_steps_per_s"] / res["single_steps_per_s"]
    res["parallel_cpp_loops_steps_per_s"] = 2 * n / min(pair_t)
    res["vector2_of_parallel_loops"] = res["vector2_steps_per_s"] / res["parallel_cpp_loops_steps_per_s"]
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(f"{args.task}, {n} steps, best of {args.repeats}:")
        print(f"  one environment: C++ loop {res['cpp_step_us']:.1f} us/step, Python loop "
              f"{res['python_step_us']:.1f} us/step: Python overhead {100 * res['python_overhead']:.1f} %")
        print(f"  make_vec(num_envs=2) on {res['vector2_threads']} threads ({res['cores']} cores): "
              f"{res['vector2_steps_per_s']:.0f} steps/s against {res['single_steps_per_s']:.0f} for one "
              f"environment: {res['vector2_speedup']:.2f} x")
        print(f"  control: two C++ loops on two threads, no pool: {res['parallel_cpp_loops_steps_per_s']:.0f} "
              f"steps/s ({res['parallel_cpp_loops_steps_per_s'] / res['single_steps_per_s']:.2f} x); the vector "
              f"reaches {100 * res['vector2_of_parallel_loops']:.0f} % of it")
    return res


if __name__ == "__main__":
    main()
