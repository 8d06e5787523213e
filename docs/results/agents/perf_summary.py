#!/usr/bin/env python3
"""Groups the symbols of a perf profile into what an update spends its time on.

    perf report -i perf.data --no-children --sort sym --stdio | python3 perf_summary.py
"""
import re
import sys

GROUPS = [
    ("matrix products: Eigen's GEMM kernel", re.compile(r"gebp_kernel|general_matrix_vector|gemv")),
    ("matrix products: packing", re.compile(r"gemm_pack_")),
    ("Adam", re.compile(r"Adam::step")),
    ("gradient zeroing and other memset", re.compile(r"memset")),
    ("target averaging", re.compile(r"soft_update_from")),
    ("kernel (page faults, system calls)", re.compile(r"^\[k\]")),
    ("waiting: helper spinning, sched_yield, hand-over",
     re.compile(r"0x0000000000000[0-9a-f]{3}$|clock_gettime|sched_yield|PairRunner|steady_clock")),
    ("malloc and brk", re.compile(r"malloc|_int_free|brk|sysmalloc|free$")),
]


def main():
    totals = {name: 0.0 for name, _ in GROUPS}
    other = 0.0
    for line in sys.stdin:
        m = re.match(r"\s+([0-9.]+)%\s+(.*)$", line)
        if not m:
            continue
        share, sym = float(m.group(1)), m.group(2).strip()
        for name, pattern in GROUPS:
            if pattern.search(sym):
                totals[name] += share
                break
        else:
            other += share
    for name, _ in GROUPS:
        print(f"  {totals[name]:5.1f} %  {name}")
    print(f"  {other:5.1f} %  everything else (activations, losses, replay, environment, evaluation)")


if __name__ == "__main__":
    main()
