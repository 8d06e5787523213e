#!/usr/bin/env bash
# The Slurm launcher against a real Slurm: `scripts/slurm-local.sh start` first (scripts/bootstrap.sh
# test does), SLURM_CONF in the environment. Usage: tests/slurm/slurm_test.sh BUILD/ductile SOURCE_DIR
#  1. the README's sweep runs as an array job and aggregates to the committed summary.csv
#     (docs/results/cluster/pendulum, made with the local launcher), while
#  2. one trial is requeued by Slurm mid-run (SIGTERM) and one is warned of its time limit (SIGUSR1,
#     it requeues itself): both resume and end tensor for tensor as a local run of the same trial;
#  3. a trial that fails (a bad --set) is named by the aggregation, and the others finish.
set -euo pipefail
bin=$(realpath "$1")
src=$(realpath "$2")
: "${SLURM_CONF:?start the local cluster first: eval \"\$(scripts/slurm-local.sh env)\"}"
tmp=$(mktemp -d)
job="" bad="" waiter=""
# (every command here ends true: a failing one would end the script under set -e with its status)
trap 'if [ -n "$waiter" ]; then kill "$waiter" 2>/dev/null || true; fi
  for j in $job $bad; do scancel "$j" >/dev/null 2>&1 || true; done; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*" >&2
  for f in "$tmp"/sweep/slurm/task_*.out; do [ -f "$f" ] && { echo "== $f" >&2; cat "$f" >&2; }; done
  exit 1
}
start=$(date +%s)
# the rows of progress.csv: wait until a trial has evaluated at its step 500 (of 1500)
wait_rows() { # wait_rows FILE N
  for _ in $(seq 1 600); do
    [ -f "$1" ] && [ "$(wc -l <"$1")" -ge "$2" ] && return 0
    sleep 0.1
  done
  fail "$1 did not reach $2 lines in 60 s"
}

# the sweep (README, "Running on a cluster")
sweep=(--env pendulum --algos td3,sac --trials 2 --steps 1500 --set td3.min_steps_learn=500
  --set sac.min_steps_learn=500 --set train.eval_interval=250)
"$bin" experiment --launcher slurm --wait "${sweep[@]}" --out "$tmp/sweep" >"$tmp/sweep.out" 2>"$tmp/sweep.err" &
waiter=$!
for _ in $(seq 1 100); do [ -s "$tmp/sweep/slurm/job_id" ] && break; sleep 0.1; done
job=$(cat "$tmp/sweep/slurm/job_id") || fail "no job id: $(cat "$tmp/sweep.err")"
# task 1 (td3, seed 1): requeued by Slurm, which sends SIGTERM; task 2 (sac, seed 0): SIGUSR1 to the
# batch script, as before the time limit, so that it requeues itself
wait_rows "$tmp/sweep/td3/seed_1/progress.csv" 3
scontrol requeue "${job}_1"
wait_rows "$tmp/sweep/sac/seed_0/progress.csv" 3
scancel --batch --signal=USR1 "${job}_2"
wait "$waiter" || fail "experiment --wait exited $?: $(cat "$tmp/sweep.err")"
echo "sweep of 4 trials with 2 interruptions: $(($(date +%s) - start)) s"
# the committed summary was made on a CPU whose flags hash to the id in made_with.txt: on another,
# a -march=native build may round differently, and the local launcher's run of the sweep here is
# the reference instead
committed=$src/docs/results/cluster/pendulum
cpu=$(grep -m1 '^flags' /proc/cpuinfo | cut -d: -f2 | tr ' ' '\n' | grep . | sort | sha256sum | cut -c1-16)
if grep -q "^cpu_flags_sha256_16 = $cpu$" "$committed/made_with.txt"; then
  reference=$committed/summary.csv
else
  echo "this CPU (flags $cpu) is not the one docs/results/cluster/pendulum was made on: the reference is a local run"
  "$bin" experiment "${sweep[@]}" --out "$tmp/local_sweep" >/dev/null 2>&1 || fail "the local sweep failed"
  reference=$tmp/local_sweep/summary.csv
fi
cmp "$tmp/sweep/summary.csv" "$reference" ||
  fail "summary.csv differs from $reference: $(diff "$tmp/sweep/summary.csv" "$reference")"
echo "summary.csv of the Slurm run is $reference, byte for byte"
for t in "1 td3 1" "2 sac 0"; do
  set -- $t
  out=$tmp/sweep/slurm/task_$1.out log=$tmp/sweep/$2/seed_$3.log
  grep -q "restart 0" "$out" && grep -q "restart 1, .*train --resume" "$out" || fail "task $1 did not run again with --resume"
  # (USR1 from the script; or TERM, which Slurm sends every process of a requeued task too)
  grep -Eq "^ductile: train stopped by signal 1[05] .* latest.safetensors saved" "$log" ||
    fail "trial $2/seed_$3 was not stopped at a step boundary: $(cat "$log")"
  # the same trial run here, without interruption
  "$bin" train --algo "$2" --env pendulum --seed "$3" --steps 1500 --set td3.min_steps_learn=500 \
    --set sac.min_steps_learn=500 --set train.eval_interval=250 --out "$tmp/local_$2_$3" >/dev/null 2>&1
  for f in final best latest; do
    cmp "$tmp/local_$2_$3/$f.safetensors" "$tmp/sweep/$2/seed_$3/$f.safetensors" ||
      fail "$2/seed_$3/$f.safetensors of the interrupted task differs from a local run's"
  done
done
grep -q "DUE TO JOB REQUEUE" "$tmp/sweep/slurm/task_1.out" || fail "task 1 was not requeued by Slurm"
grep -q "scontrol requeue\|stopped at a step boundary" "$tmp/sweep/slurm/task_2.out" || fail "task 2 did not requeue itself"
echo "interrupted trials resumed: final, best and latest identical to local runs"

# a failing trial: the script of a dry run, one trial's command given a bad --set, submitted as it is
"$bin" experiment --launcher slurm --dry-run --env pendulum --algos td3,sac --trials 1 --steps 300 \
  --out "$tmp/bad" >/dev/null
sed -i "s|^\(  1) .*\)) ;;$|\1 --set sac.tau=2) ;;|" "$tmp/bad/slurm/array.sbatch"
grep -q -- "--set sac.tau=2) ;;" "$tmp/bad/slurm/array.sbatch" || fail "could not edit the dry run's script"
bad=$(sbatch --parsable "$tmp/bad/slurm/array.sbatch")
for _ in $(seq 1 300); do squeue -h -u "$(id -un)" -o %F | grep -qx "$bad" || break; sleep 0.2; done
set +e
"$bin" experiment --algos td3,sac --aggregate "$tmp/bad" >"$tmp/bad.out" 2>"$tmp/bad.err"
rc=$?
set -e
[ "$rc" -eq 0 ] || fail "aggregating the finished trial exited $rc: $(cat "$tmp/bad.err")"
grep -q "sac/seed_0 failed (exit status 2: ductile: .*sac.tau" "$tmp/bad.err" ||
  fail "the failed trial is not named with its error: $(cat "$tmp/bad.err")"
grep -q "^td3,1," "$tmp/bad/summary.csv" && ! grep -q "^sac," "$tmp/bad/summary.csv" ||
  fail "summary.csv should hold td3's finished trial alone: $(cat "$tmp/bad/summary.csv")"
echo "a failing trial is named ($(grep -o 'sac/seed_0 failed.*' "$tmp/bad.err" | cut -c1-60)...), the other summarised"
echo "slurm test passed in $(($(date +%s) - start)) s"
