#!/usr/bin/env bash
# A robust sweep: 5 seeds x {SAC, TD3, DDPG} (ALGOS=sac,ddpg for fewer), the option set chosen on the short runs (hindsight
# relabelling k = 4, observation normalisation, 40 recipe demonstrations), 60,000 steps each (5,000
# random before learning), validation every 5,000 steps; two trials at once, one per core. Then
# every trial's best.safetensors on 40 held-out robust instances drawn with TEST_SEED, beside the
# scripted baselines on the same instances. Options after -- are added to every trial (--set ...).
#   docs/results/learning_v2/run_sweep.sh build/ductile [OUT_DIR [TEST_SEED [-- OPTIONS...]]]
# The first sweep: run_sweep.sh build/ductile (OUT_DIR docs/results/learning_v2/sweep, seed 2612,
# a seed no earlier result used). The LayerNorm sweep (SAC and DDPG):
#   ALGOS=sac,ddpg run_sweep.sh build/ductile docs/results/learning_v2/sweep_ln 2712 -- --set sac.critic_layer_norm=true \
#     --set td3.critic_layer_norm=true --set ddpg.critic_layer_norm=true --set train.eval_episodes=30
# PRESET (default robust) names the task of assets/tasks/ the trials train on and the held-out set
# is drawn from; JOBS (default 2) trials run at once; BASELINES (default
# open_loop,nearest_neighbour,mpc,oracle) the scripted baselines, `all` for all six. The
# goal-conditioned and pins sweeps of SAC with LayerNorm critics, one trial at a time each, both at once:
#   o="--set sac.critic_layer_norm=true --set train.eval_episodes=30"
#   PRESET=goal_conditioned JOBS=1 ALGOS=sac BASELINES=all run_sweep.sh build/ductile docs/results/learning_v2/sweep_gc 2812 -- $o &
#   PRESET=pins JOBS=1 ALGOS=sac BASELINES=all run_sweep.sh build/ductile docs/results/learning_v2/sweep_pins 2912 -- $o
# STEPS (default 60000) sets each trial's env steps; BASELINES=none leaves the baselines out (to be
# run by hand later, e.g. once a core is free). The longer pins sweep (80,000 steps, two trials at once):
#   STEPS=80000 PRESET=pins ALGOS=sac BASELINES=none run_sweep.sh build/ductile docs/results/learning_v2/sweep_pins80k 3112 -- $o
# The robust sweeps with more demonstrations (the precision term too, one trial per core):
#   ALGOS=sac BASELINES=none run_sweep.sh build/ductile docs/results/learning_v2/demos200_robust 3212 -- $o \
#     --set task.precision=0.5 --set train.demo_episodes=200
# (and demos1000_robust 3312 with train.demo_episodes=1000; a later --set of a key wins over the 40 above)
# and the same with 1,000 at 120,000 steps (seeds 2-4 there continued from demos1000_robust's trials,
# see docs/results/learning_v2/README.md):
#   STEPS=120000 ALGOS=sac BASELINES=none run_sweep.sh build/ductile docs/results/learning_v2/steps120k_robust 3412 -- $o \
#     --set task.precision=0.5 --set train.demo_episodes=1000
# The same with the last four control steps in the observation, at 60,000 steps, then continued to 120,000 one trial at
# a time (the trials copied to history120k_robust with `steps = 120000` in their config.toml; its set, 100 instances
# of seed 3612, drawn by hand beforehand):
#   ALGOS=sac BASELINES=none run_sweep.sh build/ductile docs/results/learning_v2/history_robust 3512 -- $o \
#     --set task.precision=0.5 --set train.demo_episodes=1000 --set task.history=4
#   STEPS=120000 JOBS=1 ALGOS=sac BASELINES=none run_sweep.sh build/ductile docs/results/learning_v2/history120k_robust 3612 -- \
#     $o --set task.precision=0.5 --set train.demo_episodes=1000 --set task.history=4
# A sweep that was cut off continues where it stopped when run again (each trial resumes exactly).
set -euo pipefail
exe=$1
out=${2:-docs/results/learning_v2/sweep}
seed=${3:-2612}
shift $(($# < 3 ? $# : 3))
extra=()
if [ $# -gt 0 ]; then
  [ "$1" = -- ] || { echo "run_sweep.sh: expected -- before the trials' options, got '$1'" >&2; exit 2; }
  shift
  extra=("$@")
fi
preset=${PRESET:-robust}
[ -f "assets/tasks/$preset.toml" ] || { echo "run_sweep.sh: no preset '$preset' in assets/tasks/" >&2; exit 2; }
test_set="$out/${preset}_test_$seed"
mkdir -p "$out"
[ -s "$test_set/index.json" ] ||
  "$exe" goals --config "assets/tasks/$preset.toml" --count 40 --seed "$seed" --out "$test_set" >/dev/null
only=(--only "${BASELINES:-open_loop,nearest_neighbour,mpc,oracle}")
[ "${BASELINES:-}" != all ] || only=()
# the baselines beside the first trials (a third process on the two cores for their minutes)
baselines=
if [ "${BASELINES:-}" != none ] && [ ! -s "$out/$preset/baselines/baselines.json" ]; then
  (start=$(date +%s)
    "$exe" baseline --goals "$test_set" "${only[@]}" --out "$out/$preset/baselines" >/dev/null
    echo "baselines on $test_set: $(($(date +%s) - start)) s" | tee -a "$out/times.txt") &
  baselines=$!
fi
learn=()
for algo in sac td3 ddpg; do learn+=(--set "$algo.min_steps_learn=5000"); done
start=$(date +%s)
"$exe" experiment --algos "${ALGOS:-sac,td3,ddpg}" --trials 5 --steps "${STEPS:-60000}" --presets "$preset" --jobs "${JOBS:-2}" "${learn[@]}" \
  --set train.eval_interval=5000 --set train.her_k=4 --set train.normalize_obs=true --set train.demo_episodes=40 \
  "${extra[@]}" --test-goals "$test_set" --out "$out"
echo "sweep: $(($(date +%s) - start)) s" | tee -a "$out/times.txt"
[ -z "$baselines" ] || wait "$baselines"
