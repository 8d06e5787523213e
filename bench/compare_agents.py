#!/usr/bin/env python3
"""ductile beside PyTorch on the same networks and batch sizes: `ductile bench agents --json` and
bench/torch_agents.py, interleaved for --rounds rounds; each side's figure is its best round,
since single figures vary by up to 2.5 times from run to run on a shared machine.

PyTorch runs with OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE removed from its environment (so that
OpenBLAS picks this CPU's own kernels); ductile and the tests keep the environment as it is.

    python3 bench/compare_agents.py [--exe build/ductile] [--rounds 3] [--seconds 2] [--json]
"""

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def run_json(cmd, env=None):
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {p.returncode}: {p.stderr.strip()}")
    return json.loads(p.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--exe", default=os.path.join(HERE, "..", "build", "ductile"))
    ap.add_argument("--python", default="/usr/bin/python3", help="the interpreter that has Debian's python3-torch")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    torch_env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    torch_env["OMP_NUM_THREADS"] = "1"
    best = {"ductile": {}, "torch": {}}
    info = {}
    for _ in range(args.rounds):
        d = run_json([args.exe, "bench", "agents", "--json", "--seconds", str(args.seconds)])
        t = run_json([args.python, os.path.join(HERE, "torch_agents.py"), "--json", "--seconds", str(args.seconds)],
                     env=torch_env)
        if "error" in t:
            print(f"PyTorch: {t['error']}; ductile only", file=sys.stderr)
        info = {k: t[k] for k in ("torch", "threads", "openblas_core") if k in t}
        info["sgemm_gflops"] = max(info.get("sgemm_gflops", 0), d["sgemm_gflops"])
        for algo in ("ddpg", "td3", "sac"):
            for key, value in (("default", d[algo]["updates_per_s"]), ("small", d["small"][algo]["updates_per_s"]),
                               ("small_wall_s", -d["small"][algo]["wall_s"])):
                best["ductile"].setdefault(algo, {})[key] = max(best["ductile"].get(algo, {}).get(key, -1e300), value)
            for key in ("default", "small"):
                if key in t:
                    best["torch"].setdefault(algo, {})[key] = max(best["torch"].get(algo, {}).get(key, 0), t[key][algo])
    for algo in best["ductile"]:
        best["ductile"][algo]["small_wall_s"] *= -1
    result = {"rounds": args.rounds, "seconds": args.seconds, **info, **best}
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"best of {args.rounds} interleaved rounds; PyTorch {info.get('torch', 'absent')}, "
          f"{info.get('threads', '-')} thread, OpenBLAS kernel {info.get('openblas_core', '-')}; "
          f"ductile's SGEMM {info['sgemm_gflops']:.0f} GFLOP/s")
    print(f"{'algo':6} {'ductile upd/s':>14} {'torch upd/s':>12} {'ratio':>6}   "
          f"{'small: ductile train s':>22} {'upd/s':>7} {'torch upd/s':>12}")
    for algo, d in best["ductile"].items():
        t = best["torch"].get(algo, {})
        td, ts = t.get("default"), t.get("small")
        print(f"{algo:6} {d['default']:14.0f} {td if td else float('nan'):12.0f} "
              f"{d['default'] / td if td else float('nan'):6.2f}   {d['small_wall_s']:22.2f} {d['small']:7.0f} "
              f"{ts if ts else float('nan'):12.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
