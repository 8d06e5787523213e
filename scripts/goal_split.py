#!/usr/bin/env python3
"""Splits held-out successes by what the scripted baselines need.

Usage: goal_split.py BASELINES.csv EPISODES.csv [EPISODES.csv ...]

BASELINES.csv is `ductile baseline --goals DIR --out D`'s D/baselines.csv, each EPISODES.csv an
`ductile eval --goals DIR --out E`'s E/episodes.csv on the same goals. For each evaluation it
prints the successes on the goals the best monotone push reaches and on those that need the
two-phase push-then-pull (the monotone push fails), and the mean final L on the latter next to the
monotone push's.
"""
import csv
import sys


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    base = {r["goal"]: r for r in csv.DictReader(open(sys.argv[1]))}
    push_ok = {g for g, r in base.items() if int(r["push_success_step"]) >= 0}
    print(f"{len(base)} goals: {len(push_ok)} reached by a monotone push, {len(base) - len(push_ok)} need a pull back")
    print("evaluation,success_push_goals,success_pull_goals,mean_L_pull_goals,monotone_push_mean_L_pull_goals")
    for path in sys.argv[2:]:
        eps = list(csv.DictReader(open(path)))
        if {e["goal"] for e in eps} != set(base):
            sys.exit(f"{path}: not evaluated on the goals of {sys.argv[1]}")
        ok = [e for e in eps if int(e["success_step"]) >= 0]
        a = sum(e["goal"] in push_ok for e in ok)
        pull = [e for e in eps if e["goal"] not in push_ok]
        L = sum(float(e["final_L"]) for e in pull) / max(1, len(pull))
        Lp = sum(float(base[e["goal"]]["push_final_L"]) for e in pull) / max(1, len(pull))
        print(f"{path},{a}/{len(push_ok)},{len(ok) - a}/{len(pull)},{L:.4f},{Lp:.4f}")


if __name__ == "__main__":
    main()
