#!/usr/bin/env bash
# The checkpoints of one preset of a sweep on another held-out set: copies every trial's
# config.toml, progress.csv and best.safetensors from SRC (SWEEP/PRESET) to DEST (so that the
# sweep's own test_best.json stays), then `experiment --aggregate DEST --test-goals SET`, which
# evaluates each best.safetensors on SET and writes DEST/summary.csv.
#   docs/results/learning_v2/run_cross.sh build/ductile SRC DEST SET [ALGOS]
# The OOD evaluation of the goal-conditioned sweep (40 goals of assets/goals/ood_family.toml drawn
# with a seed no other result uses, and the baselines that apply on them):
#   build/ductile goals --config assets/tasks/goal_conditioned.toml --family assets/goals/ood_family.toml \
#     --count 40 --seed 2813 --out docs/results/learning_v2/sweep_gc/ood_test_2813
#   build/ductile baseline --goals docs/results/learning_v2/sweep_gc/ood_test_2813 \
#     --only open_loop,oracle,nearest_neighbour --out docs/results/learning_v2/cross/gc_sweep_on_ood_2813/ood/baselines
#   run_cross.sh build/ductile docs/results/learning_v2/sweep_gc/goal_conditioned \
#     docs/results/learning_v2/cross/gc_sweep_on_ood_2813/ood docs/results/learning_v2/sweep_gc/ood_test_2813 sac
set -euo pipefail
[ $# -ge 4 ] || { echo "usage: run_cross.sh EXE SRC DEST SET [ALGOS]" >&2; exit 2; }
exe=$1 src=$2 dest=$3 set=$4 algos=${5:-sac,td3,ddpg}
[ -s "$set/index.json" ] || { echo "run_cross.sh: $set: no goal set (index.json)" >&2; exit 2; }
copied=0
for algo in ${algos//,/ }; do
  for trial in "$src/$algo"/seed_*; do
    [ -s "$trial/best.safetensors" ] || continue
    to="$dest/$algo/$(basename "$trial")"
    mkdir -p "$to"
    cp "$trial/config.toml" "$trial/progress.csv" "$trial/best.safetensors" "$to/"
    copied=$((copied + 1))
  done
done
[ "$copied" -gt 0 ] || { echo "run_cross.sh: $src: no trial of $algos with best.safetensors" >&2; exit 2; }
"$exe" experiment --aggregate "$dest" --algos "$algos" --test-goals "$set"
