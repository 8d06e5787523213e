#!/usr/bin/env bash
# A short run of the best option set of run_short.sh on the benchmark's headline preset: SAC,
# hindsight relabelling k = 4, observation normalisation, 40 demonstration episodes (the goal's
# recipe played on training instances, with their noise), 40,000 steps; then best.safetensors on
# the 20 held-out robust instances of docs/results/benchmark/robust (drawn again here with the
# same command: --seed 101), whose scripted baselines are committed there.
#   docs/results/learning_v2/run_robust_short.sh build/ductile OUT_DIR [SEED]
set -euo pipefail
exe=$1
out=$2
seed=${3:-0}
d="$out/her4_norm_demo40/seed_$seed"
mkdir -p "$d" "$out/robust_test"
[ -s "$out/robust_test/index.json" ] ||
  "$exe" goals --config assets/tasks/robust.toml --count 20 --seed 101 --out "$out/robust_test" >/dev/null
# the same instances as the committed baselines' (seeds and sines; a goal's curvature may differ
# in its last bits from another build's)
same='import json,sys; print([(g["file"], g["seed"], g["sine"]) for g in json.load(open(sys.argv[1]))["goals"]])'
cmp <(python3 -c "$same" "$out/robust_test/index.json") <(python3 -c "$same" docs/results/benchmark/robust/goals_index.json)
start=$(date +%s)
"$exe" train --algo sac --config assets/tasks/robust.toml --seed "$seed" --steps 40000 --set sac.min_steps_learn=5000 \
  --set train.eval_interval=5000 --set train.her_k=4 --set train.normalize_obs=true --set train.demo_episodes=40 \
  --out "$d" --force >"$d.log" 2>&1
echo "robust her4_norm_demo40 seed $seed: trained in $(($(date +%s) - start)) s" | tee -a "$out/times.txt"
"$exe" eval --policy "$d/best.safetensors" --goals "$out/robust_test" --json >"$d/test_eval.json"
"$exe" eval --policy "$d/best.safetensors" --goals "$out/robust_test" --out "$d/test_episodes" >/dev/null
