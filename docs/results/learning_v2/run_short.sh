#!/usr/bin/env bash
# Short tuning runs of the learning options on the nominal goal-conditioned task: SAC, one seed,
# 40,000 steps, each option added to the one before (plain; + hindsight relabelling k = 4;
# + observation normalisation; + 40 demonstration episodes), then every best.safetensors on the
# 50 held-out goals of assets/goals/test (validation picked best; the test goals were not seen in
# training).
#   docs/results/learning_v2/run_short.sh build/ductile OUT_DIR [SEED [VARIANT...]]
set -euo pipefail
exe=$1
out=$2
seed=${3:-0}
shift $(($# < 3 ? $# : 3))
chosen=("$@")
[ ${#chosen[@]} -gt 0 ] || chosen=(plain her4 her4_norm her4_norm_demo40)
common=(--algo sac --config assets/tasks/goal_conditioned.toml --seed "$seed" --steps 40000
  --set sac.min_steps_learn=5000 --set train.eval_interval=5000)
declare -A variants=(
  [plain]=""
  [her4]="--set train.her_k=4"
  [her4_norm]="--set train.her_k=4 --set train.normalize_obs=true"
  [her4_norm_demo40]="--set train.her_k=4 --set train.normalize_obs=true --set train.demo_episodes=40"
)
for v in "${chosen[@]}"; do
  d="$out/$v/seed_$seed"
  mkdir -p "$d"
  start=$(date +%s)
  # shellcheck disable=SC2086
  "$exe" train "${common[@]}" ${variants[$v]} --out "$d" --force >"$d.log" 2>&1
  echo "$v seed $seed: trained in $(($(date +%s) - start)) s" | tee -a "$out/times.txt"
  "$exe" eval --policy "$d/best.safetensors" --goals assets/goals/test --json >"$d/test_eval.json"
  "$exe" eval --policy "$d/best.safetensors" --goals assets/goals/test --set task.threshold=0.03 --json \
    >"$d/test_eval_0.03.json"
done
