#!/usr/bin/env python3
"""Bends of goal shapes with and without pins (docs/physics.md, "Contact").

For every goal of a set made with obstacles (default assets/goals/pins/), the same sine is replayed
on the free wire (`ductile goal --sine A,P,D`, the same configuration without the scene), and the
bends of both shapes are counted: a bend is a maximal run of the wire's nodes whose signed
curvature has one sign, with a peak |curvature| of at least --min-curvature (1/m), away from the
grips (the first and last tenth of the wire, where the grips' rotational springs bend it). Standard library
only. Usage: count_bends.py [--goals DIR] [--exe build/ductile] [--min-curvature 20] [--margin 0.1]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import tomllib


def curvatures(wire):
    out = []
    for i in range(1, len(wire) - 1):
        ax, ay = wire[i][0] - wire[i - 1][0], wire[i][1] - wire[i - 1][1]
        bx, by = wire[i + 1][0] - wire[i][0], wire[i + 1][1] - wire[i][1]
        turn = math.atan2(ax * by - ay * bx, ax * bx + ay * by)
        out.append(turn / (0.5 * (math.hypot(ax, ay) + math.hypot(bx, by))))
    return out


def bends(wire, min_curvature, margin=0.1):
    count, sign, peak = 0, 0, 0.0
    k_all = curvatures(wire)
    skip = int(round(margin * len(k_all)))  # the grips' own curvature at either end is not a bend
    for k in k_all[skip:len(k_all) - skip] + [0.0]:
        s = (k > 0) - (k < 0)
        if s != sign or s == 0:
            if sign != 0 and peak >= min_curvature:
                count += 1
            sign, peak = s, 0.0
        peak = max(peak, abs(k))
    return count


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--goals", default="assets/goals/pins")
    ap.add_argument("--exe", default="build/ductile")
    ap.add_argument("--min-curvature", type=float, default=20.0)
    ap.add_argument("--margin", type=float, default=0.1, help="fraction of the wire left out at either end")
    a = ap.parse_args()
    names = sorted(f for f in os.listdir(a.goals) if f.startswith("goal_") and f.endswith(".json"))
    if not names:
        sys.exit(f"no goal files in {a.goals}")
    defaults = tomllib.loads(subprocess.run([a.exe, "config"], check=True, capture_output=True, text=True).stdout)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            g = json.load(open(os.path.join(a.goals, name)))
            s = g["sine"]
            # the free wire: the goal's wire, material, grips and simulation, which must be the defaults
            for key, value in g["config"].items():
                section, field = key.split(".")
                if section in ("wire", "material", "grip", "gripper", "sim") and defaults[section][field] != value:
                    sys.exit(f"{name}: {key} = {value} is not the default; this script replays default wires only")
            free = os.path.join(tmp, name)
            subprocess.run([a.exe, "goal", "--sine", f"{s['amplitude']!r},{s['period']!r},{s['duration']!r}",
                            "--out", free], check=True, stdout=subprocess.DEVNULL)
            rows.append((name, s, bends(json.load(open(free))["wire"], a.min_curvature, a.margin),
                         bends(g["wire"], a.min_curvature, a.margin)))
    print(f"bends (runs of one curvature sign peaking at >= {a.min_curvature:g} 1/m, {a.margin:g} L to "
          f"{1 - a.margin:g} L) of the goals in {a.goals}")
    print(f"{'goal':<16}{'A (mm)':>8}{'P (s)':>8}{'D (s)':>8}{'free':>7}{'pins':>7}")
    for name, s, f, p in rows:
        print(f"{name:<16}{1e3 * s['amplitude']:>8.1f}{s['period']:>8.2f}{s['duration']:>8.2f}{f:>7}{p:>7}")
    n = len(rows)
    mf, mp = sum(r[2] for r in rows) / n, sum(r[3] for r in rows) / n
    more = sum(r[3] > r[2] for r in rows)
    print(f"mean over {n} goals: free {mf:.2f}, pins {mp:.2f}; the pins make more bends in {more} of {n}")


if __name__ == "__main__":
    main()
