#!/usr/bin/env bash
# Two options on top of the sweep's set, each on seed 0 of the robust sweep (run_sweep.sh), both at
# once (one per core): LayerNorm critics (sac.critic_layer_norm=true) and the precision term inside
# the threshold (task.precision=0.5). The same 60,000 steps, validation every 5,000 steps; then
# best.safetensors on the sweep's 40 held-out instances, at L < 0.06 and L < 0.03.
#   docs/results/learning_v2/run_ablation.sh build/ductile [SWEEP_DIR] [OUT_DIR]
set -euo pipefail
exe=$1
sweep=${2:-docs/results/learning_v2/sweep}
out=${3:-docs/results/learning_v2/ablation/robust}
test_set="$sweep/robust_test_2612"
[ -s "$test_set/index.json" ] || { echo "no $test_set: run run_sweep.sh first" >&2; exit 2; }
mkdir -p "$out"
run() { # NAME SET...
  local name=$1 d="$out/$1/seed_0" start
  shift
  mkdir -p "$d"
  start=$(date +%s)
  "$exe" train --algo sac --config assets/tasks/robust.toml --seed 0 --steps 60000 --set sac.min_steps_learn=5000 \
    --set train.eval_interval=5000 --set train.her_k=4 --set train.normalize_obs=true --set train.demo_episodes=40 \
    "$@" --out "$d" --force >"$d.log" 2>&1
  echo "$name seed 0: trained in $(($(date +%s) - start)) s" >>"$out/times.txt"
  "$exe" eval --policy "$d/best.safetensors" --goals "$test_set" --json >"$d/test_eval.json"
  "$exe" eval --policy "$d/best.safetensors" --goals "$test_set" --set task.threshold=0.03 --json >"$d/test_eval_0.03.json"
}
run layer_norm --set sac.critic_layer_norm=true &
a=$!
run precision --set task.precision=0.5 &
b=$!
wait $a
wait $b
