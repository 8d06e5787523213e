#!/usr/bin/env bash
# Command-line tests: every error path gives exit code 2 and one line naming the problem;
# the main jobs produce their files. Usage: cli_test.sh path/to/ductile source_dir
set -u
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0

# expect CODE PATTERN -- command...: exit code and a stderr line matching PATTERN
expect() {
  local code=$1 pattern=$2
  shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [ "$got" != "$code" ]; then
    echo "FAIL: '$*' exited $got, expected $code"; cat "$tmp/err"; fails=$((fails + 1)); return
  fi
  if [ -n "$pattern" ] && ! grep -qE -- "$pattern" "$tmp/err" "$tmp/out"; then
    echo "FAIL: '$*' output lacks /$pattern/"; cat "$tmp/err"; fails=$((fails + 1)); return
  fi
  if [ "$code" = 2 ] && [ "$(wc -l <"$tmp/err")" != 1 ]; then
    echo "FAIL: '$*' printed $(wc -l <"$tmp/err") lines on stderr, expected 1"; cat "$tmp/err"; fails=$((fails + 1))
  fi
}

# help and usage
expect 0 "curvature" "$bin" --help
for sub in curvature goal goals baseline rollout config verify "bench sim" "bench formulations"; do
  expect 0 "Usage|Options" "$bin" $sub --help
done
expect 2 "" "$bin"
expect 2 "subcommand|frobnicate" "$bin" frobnicate
expect 2 "--nope" "$bin" config --nope
expect 2 "not in" "$bin" train --algo $'sac\nx' --out "$tmp/bad"  # a newline in a value: still one line

# curvature
printf 'x,y\n0,0\n1,0\n1,1\n' >"$tmp/p.csv"
expect 0 "" "$bin" curvature "$tmp/p.csv"
awk 'NR == 1 { exit !($1 > 2 - 1e-12 && $1 < 2 + 1e-12) }' "$tmp/out" ||
  { echo "FAIL: right angle with unit segments should give 2"; fails=$((fails + 1)); }
printf '0,0,0\n1,0,0\n1,1,0\n' >"$tmp/p3.csv"
expect 0 "" "$bin" curvature "$tmp/p3.csv"
printf '0,0\n1,0\n1,-1\n' >"$tmp/cw.csv"
expect 0 "" "$bin" curvature --signed "$tmp/cw.csv"
awk 'NR == 1 { exit !($1 > -2 - 1e-12 && $1 < -2 + 1e-12) }' "$tmp/out" ||
  { echo "FAIL: signed clockwise turn should be -2"; fails=$((fails + 1)); }
expect 2 "cannot open" "$bin" curvature "$tmp/missing.csv"
printf '0,0\n1,zz\n2,0\n' >"$tmp/bad.csv"
expect 2 "bad.csv:2" "$bin" curvature "$tmp/bad.csv"
printf '0,0\n1,nan\n2,0\n' >"$tmp/nan.csv"
expect 2 "non-finite" "$bin" curvature "$tmp/nan.csv"
printf '0,0\n1,0\n' >"$tmp/two.csv"
expect 2 "at least 3" "$bin" curvature "$tmp/two.csv"
printf '0,0\n1,0,0\n2,0\n' >"$tmp/ragged.csv"
expect 2 "columns" "$bin" curvature "$tmp/ragged.csv"
printf '0,0\n0,0\n2,0\n' >"$tmp/dup.csv"
expect 2 "coincide" "$bin" curvature "$tmp/dup.csv"
expect 2 "directory" "$bin" curvature "$tmp"

# configuration
expect 0 "yield_stress" "$bin" config
expect 0 "" "$bin" config --set material.yield_stress=50e6
grep -q "yield_stress = 5e+07" "$tmp/out" || { echo "FAIL: --set not applied"; fails=$((fails + 1)); }
"$bin" config >"$tmp/c.toml"
expect 0 "" "$bin" config --config "$tmp/c.toml"
expect 2 "unknown configuration key 'wire.colour'" "$bin" config --set wire.colour=1
expect 2 "wire.radius.*out of range" "$bin" config --set wire.radius=-1
expect 2 "finite" "$bin" config --set material.density=nan
expect 2 "integer" "$bin" config --set sim.substeps=2.5
expect 2 "key=value" "$bin" config --set novalue
printf '[wire]\nlength = "long"\n' >"$tmp/bad.toml"
expect 2 "wire.length" "$bin" config --config "$tmp/bad.toml"
printf '[wire\n' >"$tmp/broken.toml"
expect 2 "broken.toml" "$bin" config --config "$tmp/broken.toml"
expect 2 "cannot open" "$bin" config --config "$tmp/none.toml"
# every key any command takes: the run, train and agent sections too, and --set takes each
for key in run.seed run.algo train.eval_interval train.eval_episodes train.replay_capacity \
  ddpg.min_steps_learn td3.min_steps_learn sac.min_steps_learn wire.length task.threshold; do
  grep -q "^${key#*.} = " <(awk -v s="[${key%%.*}]" '$0 == s { on = 1; next } /^\[/ { on = 0 } on' "$tmp/c.toml") ||
    { echo "FAIL: ductile config does not print $key"; fails=$((fails + 1)); }
done
expect 0 "^eval_interval = 500 " "$bin" config --set train.eval_interval=500 --set run.seed=7 --set sac.min_steps_learn=10
expect 2 "run.seed.*integer" "$bin" config --set run.seed=-1
# a wire command takes a file with every section (checked, the learning ones unused), and refuses a --set it does not use
expect 0 "wrote" "$bin" goal --sine 0.02,8,3 --config "$tmp/c.toml" --out "$tmp/goal_from_full.json"
expect 2 "does not use the \[train\] section" "$bin" goal --sine 0.02,8,3 --set train.steps=5 --out "$tmp/bad.json"

# goals
expect 0 "wrote" "$bin" goal --sine 0.02,8,3 --out "$tmp/g.json"
expect 2 "sine" "$bin" goal --sine 0.02,8 --out "$tmp/g2.json"
expect 2 "amplitude" "$bin" goal --sine -1,8,3 --out "$tmp/g2.json"
expect 2 "required" "$bin" goal --sine 0.02,8,3
[ ! -e "$tmp/g2.json" ] || { echo "FAIL: refused goal left a file"; fails=$((fails + 1)); }

# rollout
expect 0 "steps" "$bin" rollout --sine 0.02,8,3 --goal "$tmp/g.json" --steps 100 --out "$tmp/r"
grep -q '"min_self_gap"' "$tmp/r/summary.json" && grep -q '"strain_limit_exceeded": false' "$tmp/r/summary.json" ||
  { echo "FAIL: summary.json lacks min_self_gap or strain_limit_exceeded false"; fails=$((fails + 1)); }
expect 0 "warning: the outer-fibre strain passed material.strain_limit" "$bin" rollout --sine 0.02,8,3 --steps 100 \
  --set material.strain_limit=0.001 --out "$tmp/rs"
expect 2 "wire.coil_radius" "$bin" rollout --sine 0.02,8,3 --steps 2 --set wire.coil_radius=1e-4 --out "$tmp/rc"
for f in trajectory.csv final_points.csv summary.json; do
  [ -s "$tmp/r/$f" ] || { echo "FAIL: rollout did not write $f"; fails=$((fails + 1)); }
done
[ "$(wc -l <"$tmp/r/trajectory.csv")" = 101 ] || { echo "FAIL: trajectory rows"; fails=$((fails + 1)); }
head -1 "$tmp/r/trajectory.csv" | grep -q "^step,time,action,gripper_position,F_x" || { echo "FAIL: header"; fails=$((fails + 1)); }
printf 'action\n-1\n-1\n0.5\n0\n' >"$tmp/a.csv"
expect 0 "4 steps" "$bin" rollout --actions "$tmp/a.csv" --out "$tmp/ra"
printf -- '-1\n2\n' >"$tmp/a_range.csv"
expect 2 "outside \[-1, 1\]" "$bin" rollout --actions "$tmp/a_range.csv" --out "$tmp/rb"
printf -- '-1\nnan\n' >"$tmp/a_nan.csv"
expect 2 "non-finite" "$bin" rollout --actions "$tmp/a_nan.csv" --out "$tmp/rb"
expect 2 "exactly one|excludes" "$bin" rollout --out "$tmp/rb"
expect 2 "excludes" "$bin" rollout --sine 0.02,8,3 --actions "$tmp/a.csv" --out "$tmp/rb"
expect 2 "different configuration.*wire.radius" "$bin" rollout --sine 0.02,8,3 --goal "$tmp/g.json" --set wire.radius=5e-4 --out "$tmp/rb"
expect 2 "cannot open" "$bin" rollout --sine 0.02,8,3 --goal "$tmp/none.json" --out "$tmp/rb"
printf '{"format": "ductile-goal"' >"$tmp/trunc.json"
expect 2 "not valid JSON" "$bin" rollout --sine 0.02,8,3 --goal "$tmp/trunc.json" --out "$tmp/rb"
touch "$tmp/afile"
expect 2 "not a directory" "$bin" rollout --sine 0.02,8,3 --out "$tmp/afile"
if [ "$(id -u)" != 0 ]; then
  mkdir "$tmp/ro" && chmod 500 "$tmp/ro"
  expect 2 "not writable" "$bin" rollout --sine 0.02,8,3 --out "$tmp/ro"
fi
[ ! -e "$tmp/rb" ] || [ -z "$(ls -A "$tmp/rb")" ] || { echo "FAIL: a refused rollout left files"; fails=$((fails + 1)); }

# verify
# (the sanitizer run, DUCTILE_SANITIZED=1, runs the checks once: the text report and the other
# wires repeat the same check code, which Verify.AllChecksPassAtTheDefaults and
# Verify.ChecksHoldForAnotherMaterialAndRadius run under the sanitizers too; about 60 s of CPU there)
sanitizers=${DUCTILE_SANITIZED:-}
[ -n "$sanitizers" ] || expect 0 "PASS" "$bin" verify
expect 0 '"checks"' "$bin" verify --json
python3 -c "import json,sys; d=json.load(open('$tmp/out')); assert all(c['pass'] for c in d['checks']) and len(d['checks'])==22" ||
  { echo "FAIL: verify --json"; fails=$((fails + 1)); }
[ -n "$sanitizers" ] || expect 0 "PASS" "$bin" verify --set wire.radius=1e-3
expect 2 "out of range" "$bin" verify --set wire.radius=0
expect 2 "material.hardening_modulus" "$bin" verify --set material.hardening_modulus=1e12
expect 2 "material.curve_stress_ratio" "$bin" verify --set "material.curve_stress_ratio=[1, 1.2, 1.1, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8]"
[ -n "$sanitizers" ] || expect 0 "PASS" "$bin" verify --set wire.length=0.3

# outputs: a FIFO (or device) is never replaced, a symlink is replaced itself and its target left alone
mkfifo "$tmp/fifo"
expect 2 "exists and is not a regular file" "$bin" goal --sine 0.02,8,1 --out "$tmp/fifo"
[ -p "$tmp/fifo" ] || { echo "FAIL: the FIFO was replaced"; fails=$((fails + 1)); }
echo keep >"$tmp/victim"
ln -s "$tmp/victim" "$tmp/link.json"
expect 0 "" "$bin" goal --sine 0.02,8,1 --out "$tmp/link.json"
[ "$(cat "$tmp/victim")" = keep ] && [ -f "$tmp/link.json" ] && [ ! -L "$tmp/link.json" ] ||
  { echo "FAIL: writing over a symlink went through it"; fails=$((fails + 1)); }
ls "$tmp" | grep -q '\.tmp\.' && { echo "FAIL: a temporary file was left behind"; fails=$((fails + 1)); }

# render --video runs ffmpeg without a shell: a stand-in ffmpeg on PATH records its arguments
mkdir -p "$tmp/fakebin"
cat >"$tmp/fakebin/ffmpeg" <<'SH'
#!/bin/sh
for a in "$@"; do printf '%s\n' "$a"; done >"$FFARGS"
for a in "$@"; do last=$a; done
: >"$last"
SH
chmod +x "$tmp/fakebin/ffmpeg"
evil="v'\$(touch INJECTED)'.mp4"  # a name that closes the quote: a shell would run the touch
expect 0 "wrote" env -C "$tmp" FFARGS="$tmp/ffargs" PATH="$tmp/fakebin:$PATH" "$bin" render --sine 0.02,8,1 \
  --steps 4 --size 160x120 --out "$tmp/vf" --video "$evil"
[ ! -e "$tmp/INJECTED" ] && [ -e "$tmp/$evil" ] && [ "$(tail -1 "$tmp/ffargs")" = "$evil" ] ||
  { echo "FAIL: render --video passed its name through a shell"; fails=$((fails + 1)); }
expect 1 "ffmpeg is not installed" env PATH=/nonexistent "$bin" render --sine 0.02,8,1 --steps 2 --size 160x120 \
  --out "$tmp/vn" --video "$tmp/vn.mp4"

# render
expect 0 "wrote 3 frames of 160x120" "$bin" render --sine 0.02,8,3 --steps 10 --every 5 --size 160x120 --out "$tmp/frames"
[ -s "$tmp/frames/frame_000002.png" ] || { echo "FAIL: render did not write frame_000002.png"; fails=$((fails + 1)); }
python3 - "$tmp/frames/frame_000000.png" <<'PY' || { echo "FAIL: frame is not a 160x120 PNG"; fails=$((fails + 1)); }
import struct, sys
d = open(sys.argv[1], 'rb').read(24)
assert d[:8] == b'\x89PNG\r\n\x1a\n' and struct.unpack('>II', d[16:24]) == (160, 120)
PY
expect 0 "" "$bin" render --actions "$tmp/a.csv" --goal "$tmp/g.json" --color-by curvature --size 64x48 --out "$tmp/frames2"
for bad in 0x10 10x0 -5x5 99999x10 abc 10x10x10; do
  expect 2 "size" "$bin" render --sine 0.02,8,3 --size "$bad" --out "$tmp/fb"
done
expect 2 "font" "$bin" render --sine 0.02,8,3 --font "$tmp/none.ttf" --out "$tmp/fb"
expect 2 "TrueType" "$bin" render --sine 0.02,8,3 --font "$tmp/a.csv" --out "$tmp/fb"
DUCTILE_ASSETS=/nonexistent expect 2 "" "$bin" render --sine 0.02,8,3 --font "$tmp/none.ttf" --out "$tmp/fb"
expect 2 "not a directory" "$bin" render --sine 0.02,8,3 --out "$tmp/afile"
expect 2 "color-by|plastic" "$bin" render --sine 0.02,8,3 --color-by rainbow --out "$tmp/fb"
[ ! -e "$tmp/fb" ] || [ -z "$(ls -A "$tmp/fb")" ] || { echo "FAIL: a refused render left files"; fails=$((fails + 1)); }
if command -v ffmpeg >/dev/null 2>&1; then
  expect 0 "wrote .*v.mp4" "$bin" render --sine 0.02,8,3 --steps 10 --size 64x48 --out "$tmp/fv" --video "$tmp/v.mp4"
  [ -s "$tmp/v.mp4" ] || { echo "FAIL: no video"; fails=$((fails + 1)); }
else
  expect 1 "ffmpeg is not installed" "$bin" render --sine 0.02,8,3 --steps 10 --size 64x48 --out "$tmp/fv" --video "$tmp/v.mp4"
fi
expect 0 "frames_per_s_with_png" "$bin" bench render --frames 20 --json

# learning
small="--set sac.hidden1=16 --set sac.hidden2=16 --set sac.min_steps_learn=100 --set train.eval_interval=150 --set train.eval_episodes=1"
expect 0 "done" "$bin" train --algo sac --env pendulum --steps 300 $small --out "$tmp/run"
for f in config.toml progress.csv latest.safetensors best.safetensors final.safetensors; do
  [ -s "$tmp/run/$f" ] || { echo "FAIL: train did not write $f"; fails=$((fails + 1)); }
done
expect 0 "done" "$bin" train --resume "$tmp/run" --steps 450
# a run's config.toml as --config: its [run] keys apply, a flag given on the command line wins over them
expect 0 "done" "$bin" train --config "$tmp/run/config.toml" --seed 3 --steps 150 --out "$tmp/run_from_config"
grep -q '^algo = "sac"' "$tmp/run_from_config/config.toml" && grep -q '^env = "pendulum"' "$tmp/run_from_config/config.toml" &&
  grep -q '^seed = "3"' "$tmp/run_from_config/config.toml" && grep -q '^hidden1 = 16' "$tmp/run_from_config/config.toml" ||
  { echo "FAIL: train --config of a run's config.toml"; fails=$((fails + 1)); }
expect 2 "run.seed: this command does not use the \[run\] section" "$bin" train --resume "$tmp/run" --set run.seed=4
[ "$(wc -l <"$tmp/run/progress.csv")" = 4 ] || { echo "FAIL: resumed progress rows"; fails=$((fails + 1)); }
expect 0 "episode" "$bin" eval --policy "$tmp/run/final.safetensors" --episodes 2 --out "$tmp/ev"
[ -s "$tmp/ev/episodes.csv" ] || { echo "FAIL: eval did not write episodes.csv"; fails=$((fails + 1)); }
expect 2 "observation size 3 .* 15" "$bin" rollout --policy "$tmp/run/final.safetensors" --out "$tmp/rp"
wsmall="--set td3.hidden1=16 --set td3.hidden2=16 --set td3.min_steps_learn=50 --set train.eval_interval=100 --set wire.segments_per_metre=200"
expect 0 "done" "$bin" train --algo td3 --env wire --steps 100 $wsmall --goal "$tmp/g.json" --out "$tmp/wrun" --set wire.segments_per_metre=1000 --frames-every 250
[ -s "$tmp/wrun/frames/eval_0000/frame_000003.png" ] || { echo "FAIL: train --frames-every wrote no frames"; fails=$((fails + 1)); }
# (an episode of 60 steps: a frame per step; the run's 1000 took most of this test's time)
expect 0 "success|no success" "$bin" eval --policy "$tmp/wrun/final.safetensors" --set task.episode_steps=60 \
  --out "$tmp/wev" --frames "$tmp/wevf"
[ -s "$tmp/wevf/frame_000059.png" ] && [ ! -e "$tmp/wevf/frame_000060.png" ] || { echo "FAIL: eval --frames"; fails=$((fails + 1)); }
[ -s "$tmp/wev/trajectory.csv" ] || { echo "FAIL: wire eval did not write trajectory.csv"; fails=$((fails + 1)); }
expect 0 "steps" "$bin" rollout --policy "$tmp/wrun/final.safetensors" --goal "$tmp/g.json" --steps 20 --out "$tmp/wro"
expect 0 "frames" "$bin" render --policy "$tmp/wrun/final.safetensors" --steps 10 --every 5 --size 64x48 --out "$tmp/wfr"
expect 2 "algo" "$bin" train --algo ppo --out "$tmp/bad"
expect 2 "env" "$bin" train --env cartpole --out "$tmp/bad"
expect 2 "unknown configuration key 'sac.colour'" "$bin" train --set sac.colour=1 --out "$tmp/bad"
expect 2 "sac.batch_size.*out of range" "$bin" train --set sac.batch_size=0 --out "$tmp/bad"
expect 2 "--out" "$bin" train --algo sac
expect 2 "config.toml" "$bin" train --resume "$tmp/nothing"
expect 2 "cannot open" "$bin" eval --policy "$tmp/none.safetensors" --out "$tmp/bad"
head -c 100 "$tmp/run/final.safetensors" >"$tmp/trunc.safetensors"
expect 2 "truncated" "$bin" eval --policy "$tmp/trunc.safetensors" --out "$tmp/bad"
python3 -c "import sys; d=bytearray(open(sys.argv[1],'rb').read()); d[-5]^=0xff; open(sys.argv[2],'wb').write(d)" \
  "$tmp/run/final.safetensors" "$tmp/corrupt.safetensors"
expect 2 "checksum" "$bin" eval --policy "$tmp/corrupt.safetensors" --out "$tmp/bad"
# a version-1 checkpoint (its checksum, decimal, of the data only) is read with a warning, and
# upgrade-checkpoint rewrites it as version 2 with the same tensors
python3 - "$tmp/run/final.safetensors" "$tmp/v1.safetensors" <<'PY'
import json, struct, sys
b = open(sys.argv[1], "rb").read()
n = struct.unpack("<Q", b[:8])[0]
h, data = json.loads(b[8:8 + n]), b[8 + n:]
x = 1469598103934665603
for c in data:
    x = ((x ^ c) * 1099511628211) % 2**64
h["__metadata__"].update(version="1", checksum=str(x))
t = json.dumps(h, separators=(",", ":")).encode()
t += b" " * (-(len(t) + 8) % 8)
open(sys.argv[2], "wb").write(struct.pack("<Q", len(t)) + t + data)
PY
expect 0 "" "$bin" eval --policy "$tmp/v1.safetensors" --out "$tmp/evv1"
grep -q "warning: .*v1.safetensors is a version-1 checkpoint, read as legacy input" "$tmp/err" ||
  { echo "FAIL: no warning for a version-1 checkpoint: $(cat "$tmp/err")"; fails=$((fails + 1)); }
expect 0 "checkpoint version 2" "$bin" upgrade-checkpoint "$tmp/v1.safetensors" --out "$tmp/v2.safetensors"
"$bin" eval --policy "$tmp/v2.safetensors" --out "$tmp/evv2" >"$tmp/out2" 2>"$tmp/err"
! grep -q warning "$tmp/err" && cmp -s "$tmp/evv1/episodes.csv" "$tmp/evv2/episodes.csv" ||
  { echo "FAIL: the upgraded checkpoint evaluates differently: $(cat "$tmp/err")"; fails=$((fails + 1)); }
expect 2 "cannot open" "$bin" upgrade-checkpoint "$tmp/nope.safetensors" --out "$tmp/v2b.safetensors"
# a large file is refused on its header, before its data is read (1 GiB, sparse, under 900 MB of
# address space: reading it whole could not even allocate)
# (AddressSanitizer reserves terabytes of address space: there the limit is left out)
truncate -s 1G "$tmp/sparse.safetensors"
limit=900000
[ -z "${ASAN_OPTIONS:-}" ] || limit=unlimited
(ulimit -v "$limit"; exec "$bin" eval --policy "$tmp/sparse.safetensors" --out "$tmp/bad") >/dev/null 2>"$tmp/err"
code=$?
[ "$code" = 2 ] && grep -q "sparse.safetensors: corrupted checkpoint (the header is not valid JSON)" "$tmp/err" ||
  { echo "FAIL: a 1 GiB sparse checkpoint: exit $code, $(cat "$tmp/err")"; fails=$((fails + 1)); }
rm -f "$tmp/sparse.safetensors"
expect 2 "unknown algorithm" "$bin" experiment --algos ddpg,ppo --out "$tmp/bad"
expect 0 "^/.*/ductile train --algo td3 --env wire --seed 1" "$bin" experiment --algos td3 --trials 2 --print-commands --out "$tmp/x"
# each printed line runs as it is, from another directory with an empty PATH; a word with a space is quoted
"$bin" experiment --algos td3 --trials 1 --print-commands --goal "a b.json" --out "$tmp/x" >"$tmp/cmds"
(cd / && env PATH= /bin/bash -c "$(head -n 1 "$tmp/cmds") --help" >/dev/null 2>&1) ||
  { echo "FAIL: a --print-commands line does not run: $(head -n 1 "$tmp/cmds")"; fails=$((fails + 1)); }
grep -q "^/.* --goal '/.*/a b.json'$" "$tmp/cmds" || { echo "FAIL: --print-commands does not quote: $(cat "$tmp/cmds")"; fails=$((fails + 1)); }
mkdir -p "$tmp/agg/sac/seed_0"
cp "$tmp/run/progress.csv" "$tmp/agg/sac/seed_0/"
expect 0 "figure3" "$bin" experiment --algos sac --aggregate "$tmp/agg"
[ -s "$tmp/agg/figure3.png" ] && [ -s "$tmp/agg/summary.csv" ] || { echo "FAIL: aggregate"; fails=$((fails + 1)); }
expect 2 "nothing: no such experiment directory" "$bin" experiment --algos sac --aggregate "$tmp/nothing"
# a progress.csv whose header was reordered over its rows: env_steps no longer counts up, refused
mkdir -p "$tmp/agg_shuffled/sac/seed_0"
awk -F, -v OFS=, 'NR == 1 { t = $1; $1 = $2; $2 = t } { print }' "$tmp/run/progress.csv" >"$tmp/agg_shuffled/sac/seed_0/progress.csv"
expect 2 "progress.csv: env_steps of data row" "$bin" experiment --algos sac --aggregate "$tmp/agg_shuffled"
mkdir -p "$tmp/empty_exp"
expect 2 "empty_exp: no trials of sac" "$bin" experiment --algos sac --aggregate "$tmp/empty_exp"

# aggregation is linear in the rows of progress.csv (the curve is drawn at 500 of them at most):
# 250,000 evaluations took about 40 s when every row's band was bootstrapped
mkdir -p "$tmp/long_agg/sac/seed_0"
awk 'BEGIN { print "env_steps,eval_return_mean,success"; for (i = 1; i <= 250000; i++) print i * 10 "," (0 - i % 977) ",0" }' \
  >"$tmp/long_agg/sac/seed_0/progress.csv"
expect 0 "figure3" timeout 30 "$bin" experiment --algos sac --aggregate "$tmp/long_agg"

# a signal stops train at a step boundary with exit 75 and latest saved; --resume ends as an
# uninterrupted run, byte for byte
# (long enough that the signal lands mid-run in a Release build; the sanitizer build, several
# times slower, runs DUCTILE_SIGNAL_STEPS)
sigsteps=${DUCTILE_SIGNAL_STEPS:-2500}
sigrun="--algo sac --env pendulum --seed 2 --steps $sigsteps --set sac.min_steps_learn=200 --set sac.hidden1=32 --set sac.hidden2=32 --set train.eval_interval=100"
"$bin" train $sigrun --out "$tmp/sig_ref" >/dev/null 2>&1
"$bin" train $sigrun --out "$tmp/sig" >"$tmp/sig.out" 2>"$tmp/sig.err" &
pid=$!
for _ in $(seq 1 300); do [ -f "$tmp/sig/progress.csv" ] && [ "$(wc -l <"$tmp/sig/progress.csv")" -ge 3 ] && break; sleep 0.05; done
kill -TERM "$pid"
wait "$pid"
code=$?
if [ "$code" != 75 ] || ! grep -q "^ductile: train stopped by signal 15 (Terminated) at step [0-9]* of $sigsteps; latest.safetensors saved" "$tmp/sig.err" ||
  ! grep -q "interrupted" "$tmp/sig.out"; then
  echo "FAIL: SIGTERM: exit $code, $(tail -n 1 "$tmp/sig.err")"; fails=$((fails + 1))
fi
# (the rows' wall times moved on by 1000 s, so that a clock started again at 0 shows)
awk -F, 'BEGIN { OFS = "," } NR > 1 { $2 = $2 + 1000 } { print }' "$tmp/sig/progress.csv" >"$tmp/sig_progress" &&
  cp "$tmp/sig_progress" "$tmp/sig/progress.csv"
expect 0 "done" "$bin" train --resume "$tmp/sig"
# the resumed run's clock goes on from the rows it kept (wall_time_s never falls)
awk -F, 'NR > 2 && $2 + 0 < prev { bad = 1 } NR > 1 { prev = $2 + 0 } END { exit bad }' "$tmp/sig/progress.csv" ||
  { echo "FAIL: wall_time_s falls across a resume: $(cut -d, -f1,2 "$tmp/sig/progress.csv" | tr '\n' ' ')"; fails=$((fails + 1)); }
for f in final best latest; do
  cmp -s "$tmp/sig_ref/$f.safetensors" "$tmp/sig/$f.safetensors" ||
    { echo "FAIL: $f.safetensors after a SIGTERM and --resume differs from an uninterrupted run's"; fails=$((fails + 1)); }
done
# the run lock is the directory's: deleting RUN_DIR/.lock mid-run lets no second writer in
"$bin" train ${sigrun/--steps $sigsteps/--steps $((sigsteps * 3))} --out "$tmp/lk" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 300); do [ -f "$tmp/lk/progress.csv" ] && [ "$(wc -l <"$tmp/lk/progress.csv")" -ge 2 ] && break; sleep 0.05; done
rm -f "$tmp/lk/.lock"
expect 2 "lk: in use by another ductile train" "$bin" train --resume "$tmp/lk"
kill -TERM "$pid"
wait "$pid"
# a writer killed mid-write leaves a temporary: the next holder of the lock removes it (once a
# minute old; a younger one may be another writer's)
touch -d '-2 minutes' "$tmp/lk/progress.csv.tmp.0123456789abcdef"
touch "$tmp/lk/best.safetensors.tmp.fedcba9876543210"
expect 0 "done" "$bin" train --resume "$tmp/lk" --steps 1
[ ! -e "$tmp/lk/progress.csv.tmp.0123456789abcdef" ] && [ -e "$tmp/lk/best.safetensors.tmp.fedcba9876543210" ] ||
  { echo "FAIL: stray temporaries: $(ls -a "$tmp/lk")"; fails=$((fails + 1)); }
# the local launcher passes a signal on to its trials, which save; it exits 75 too
sigexp="--env pendulum --algos sac --trials 2 --jobs 2 --steps $sigsteps --set sac.min_steps_learn=200 --set sac.hidden1=32 --set sac.hidden2=32 --set train.eval_interval=100"
"$bin" experiment $sigexp --out "$tmp/sig_exp" >/dev/null 2>"$tmp/sig_exp.err" &
pid=$!
for _ in $(seq 1 300); do [ -f "$tmp/sig_exp/sac/seed_1/progress.csv" ] && [ "$(wc -l <"$tmp/sig_exp/sac/seed_1/progress.csv")" -ge 3 ] && break; sleep 0.05; done
kill -TERM "$pid"
wait "$pid"
code=$?
[ "$code" = 75 ] && grep -q "stopped by signal 10" "$tmp/sig_exp/sac/seed_0.log" && grep -q "stopped by signal 10" "$tmp/sig_exp/sac/seed_1.log" ||
  { echo "FAIL: experiment on SIGTERM: exit $code; $(tail -n 2 "$tmp/sig_exp.err")"; fails=$((fails + 1)); }
# aggregating it names each trial with where it stands, and finds nothing finished
"$bin" experiment --algos sac --aggregate "$tmp/sig_exp" >/dev/null 2>"$tmp/err"
code=$?
[ "$code" = 2 ] && grep -q "sac/seed_0 is not finished (evaluated at step [0-9]* of $sigsteps)" "$tmp/err" &&
  grep -q "sig_exp: no finished trials of sac yet" "$tmp/err" ||
  { echo "FAIL: aggregate of stopped trials: exit $code, $(cat "$tmp/err")"; fails=$((fails + 1)); }
# the same command again continues both trials from their latest.safetensors (the rows before the
# stop stay as they were), to the files of an uninterrupted run; once more, it keeps them untouched.
# Other options, or a failed trial, are refused before any trial runs
expect 2 "sig_exp/sac/seed_0: holds a trial started with other options" "$bin" experiment $sigexp --set sac.tau=0.01 --out "$tmp/sig_exp"
expect 2 "sig_exp/sac/seed_0: holds a trial started with other options" "$bin" experiment ${sigexp/--steps $sigsteps/--steps 7} --out "$tmp/sig_exp"
# (trials from builds before TRIAL.command: only the steps are compared)
cp -r "$tmp/sig_exp" "$tmp/sig_old" && rm "$tmp/sig_old/sac/"*.command
expect 2 "sig_old/sac/seed_0: holds a trial of $sigsteps steps, not 7" "$bin" experiment ${sigexp/--steps $sigsteps/--steps 7} --out "$tmp/sig_old"
head -n 3 "$tmp/sig_exp/sac/seed_1/progress.csv" >"$tmp/sig_rows"
expect 0 "resumed .*sig_exp/sac/seed_1" "$bin" experiment $sigexp --out "$tmp/sig_exp"
head -n 3 "$tmp/sig_exp/sac/seed_1/progress.csv" | cmp -s - "$tmp/sig_rows" ||
  { echo "FAIL: a continued trial rewrote the rows from before its stop"; fails=$((fails + 1)); }
"$bin" train ${sigrun/--seed 2/--seed 1} --out "$tmp/sig_ref1" >/dev/null 2>&1
for f in final best; do
  cmp -s "$tmp/sig_ref1/$f.safetensors" "$tmp/sig_exp/sac/seed_1/$f.safetensors" ||
    { echo "FAIL: $f.safetensors of a stopped and continued experiment's trial differs from an uninterrupted run's"; fails=$((fails + 1)); }
done
touch -d '-1 minute' "$tmp/sig_exp/sac/seed_0/final.safetensors"
touch "$tmp/sig_marker"
expect 0 "kept .*sig_exp/sac/seed_0 \(finished\)" "$bin" experiment $sigexp --out "$tmp/sig_exp"
[ ! "$tmp/sig_exp/sac/seed_0/final.safetensors" -nt "$tmp/sig_marker" ] && ! grep -q "resumed\|started" "$tmp/err" ||
  { echo "FAIL: an experiment run again over finished trials ran them: $(cat "$tmp/err")"; fails=$((fails + 1)); }
cp -r "$tmp/sig_exp" "$tmp/sig_fail" && rm "$tmp/sig_fail/sac/seed_1/final.safetensors" && echo 1 >"$tmp/sig_fail/sac/seed_1.status"
expect 2 "sig_fail/sac/seed_1 failed \(exit status 1" "$bin" experiment $sigexp --out "$tmp/sig_fail"

# the Slurm launcher's script (tests/slurm runs it on a real Slurm), and what it refuses
expect 2 "--partition is an option of --launcher slurm" "$bin" experiment --algos sac --partition x --out "$tmp/sl"
expect 2 "--jobs is an option of --launcher local" "$bin" experiment --algos sac --launcher slurm --jobs 2 --out "$tmp/sl"
expect 2 "--time .* is not a time limit" "$bin" experiment --algos sac --launcher slurm --dry-run --time $'1:00\n#SBATCH --x' --out "$tmp/sl"
expect 2 "--mem .* is not a memory size" "$bin" experiment --algos sac --launcher slurm --dry-run --mem lots --out "$tmp/sl"
expect 2 "--sbatch .* is not one sbatch option" "$bin" experiment --algos sac --launcher slurm --dry-run --sbatch $'--qos=a\nrm -rf /' --out "$tmp/sl"
expect 2 "--signal-lead 600 s is not shorter than --time 10:00" "$bin" experiment --algos sac --launcher slurm --dry-run --time 10:00 --signal-lead 600 --out "$tmp/sl"
expect 2 "--time .* is out of range" "$bin" experiment --algos sac --launcher slurm --dry-run --time 99999999999999999999 --out "$tmp/sl"
expect 2 "without blanks" "$bin" experiment --algos sac --launcher slurm --dry-run --out "$tmp/s l"
expect 2 "--wait and --dry-run" "$bin" experiment --algos sac --launcher slurm --dry-run --wait --out "$tmp/sl"
expect 0 "array.sbatch \(4 array tasks\)" "$bin" experiment --algos sac,td3 --trials 2 --env pendulum --launcher slurm --dry-run \
  --partition gpu --time 30:00 --mem 4G --cpus-per-task 2 --sbatch=--account=lab --out "$tmp/sl"
for line in "#SBATCH --array=0-3" "#SBATCH --requeue" "#SBATCH --signal=B:USR1@120" "#SBATCH --partition=gpu" \
  "#SBATCH --time=30:00" "#SBATCH --mem=4G" "#SBATCH --cpus-per-task=2" "#SBATCH --account=lab"; do
  grep -qx -- "$line" "$tmp/sl/slurm/array.sbatch" || { echo "FAIL: array.sbatch lacks '$line'"; fails=$((fails + 1)); }
done
bash -n "$tmp/sl/slurm/array.sbatch" || { echo "FAIL: array.sbatch is not valid bash"; fails=$((fails + 1)); }
[ "$(wc -l <"$tmp/sl/slurm/trials.txt")" = 4 ] || { echo "FAIL: slurm/trials.txt"; fails=$((fails + 1)); }
expect 1 "sbatch is not installed" env PATH=/nonexistent "$bin" experiment --algos sac --launcher slurm --out "$tmp/sl2"
# presets: one group of trials each, with the preset as --config
expect 0 "/robust/sac/seed_0 .*--config /.*/assets/tasks/robust.toml" "$bin" experiment --algos sac --trials 1 --presets robust,pins --print-commands --out "$tmp/pr"
grep -q "/pins/sac/seed_0 " "$tmp/out" || { echo "FAIL: --presets pins"; fails=$((fails + 1)); }
expect 2 "no preset 'nosuch'" "$bin" experiment --algos sac --presets nosuch --print-commands --out "$tmp/pr"
expect 2 "excludes|--config" "$bin" experiment --algos sac --presets robust --config x.toml --print-commands --out "$tmp/pr"

# the goal-conditioned task: goal sets, baselines, evaluation over a set
coarse="--set wire.segments_per_metre=300 --set task.episode_steps=30"
# an evaluation of one very long episode shows its progress (over control steps, not episodes)
"$bin" train --algo td3 --env wire --steps 2 $coarse --out "$tmp/wrun" >/dev/null 2>&1
timeout 8 "$bin" eval --policy "$tmp/wrun/final.safetensors" --set task.episode_steps=100000000 --episodes 1 \
  --out "$tmp/wev" >/dev/null 2>"$tmp/err"
code=$?
[ "$code" = 124 ] && grep -q "^eval: [0-9]* of 100000000 control steps" "$tmp/err" ||
  { echo "FAIL: a long eval episode: exit $code, $(head -c 300 "$tmp/err")"; fails=$((fails + 1)); }
expect 0 "wrote 3 goals" "$bin" goals --count 3 --seed 2 $coarse --out "$tmp/gset"
[ -s "$tmp/gset/index.json" ] && [ -s "$tmp/gset/goal_0002.json" ] || { echo "FAIL: goals wrote no set"; fails=$((fails + 1)); }
expect 2 "already holds a goal set" "$bin" goals --count 3 $coarse --out "$tmp/gset"
[ -e "$tmp/gset/.lock" ] && { echo "FAIL: a finished goal set kept its lock file"; fails=$((fails + 1)); }
# a second writer on a set being written is refused (the first one's lock held here by flock)
mkdir -p "$tmp/gbusy" && { flock "$tmp/gbusy/.lock" sleep 5 & }
sleep 0.5
expect 2 "in use by another ductile goals" "$bin" goals --count 3 $coarse --out "$tmp/gbusy"
[ -e "$tmp/gbusy/index.json" ] && { echo "FAIL: a second goals writer wrote into a set in use"; fails=$((fails + 1)); }
wait
expect 2 "goals.amplitude.*minimum above its maximum" "$bin" goals --count 3 --set goals.amplitude=[0.04,0.01] --out "$tmp/bad"
expect 2 "task.mode" "$bin" config --set task.mode=\"random\"
expect 0 "two_phase" "$bin" baseline --goals "$tmp/gset" $coarse --only monotone_push,two_phase,nearest_neighbour --library 20 --json
expect 2 "not a directory" "$bin" baseline --goals "$tmp/nothing" $coarse
gsmall="--config $src/assets/tasks/goal_conditioned.toml $coarse --set sac.hidden1=16 --set sac.hidden2=16 --set sac.min_steps_learn=20 --set train.eval_interval=30 --set train.eval_episodes=2"
expect 0 "done" "$bin" train --algo sac --steps 60 $gsmall --out "$tmp/grun"
expect 0 "success_rate" "$bin" eval --policy "$tmp/grun/best.safetensors" --goals "$tmp/gset" --json
grep -q '"episodes": 3' "$tmp/out" || { echo "FAIL: eval --goals should run one episode per goal"; fails=$((fails + 1)); }
expect 0 "success rate" "$bin" eval --policy "$tmp/grun/best.safetensors" --goals "$tmp/gset" --episodes 4 --out "$tmp/gev"
[ "$(wc -l <"$tmp/gev/episodes.csv")" = 5 ] || { echo "FAIL: eval --goals episodes.csv rows"; fails=$((fails + 1)); }
expect 2 "needs --out DIR or --json" "$bin" eval --policy "$tmp/grun/best.safetensors"
expect 2 "goal was made with a different configuration" "$bin" eval --policy "$tmp/grun/best.safetensors" --goals "$src/assets/goals/test" --json
head -1 "$tmp/grun/progress.csv" | grep -q "success_rate,final_L_mean,critic_loss,actor_loss,q_mean" ||
  { echo "FAIL: progress.csv columns"; fails=$((fails + 1)); }
mkdir -p "$tmp/gagg/sac" && cp -r "$tmp/grun" "$tmp/gagg/sac/seed_0"
expect 0 "summary.csv" "$bin" experiment --algos sac --aggregate "$tmp/gagg" --test-goals "$tmp/gset"
head -1 "$tmp/gagg/summary.csv" | grep -q "test_success_rate_mean" && [ -s "$tmp/gagg/sac/seed_0/test_best.json" ] ||
  { echo "FAIL: experiment --test-goals"; fails=$((fails + 1)); }
expect 2 "no algorithm" "$bin" experiment --algos '' --aggregate "$tmp/gagg"
[ -s "$tmp/gagg/test_success_curve.csv" ] && [ -s "$tmp/gagg/test_success_curve.png" ] &&
  head -1 "$tmp/gagg/summary.csv" | grep -q "test_success_0.03_iqm_lo" ||
  { echo "FAIL: experiment --test-goals: curve and IQM columns"; fails=$((fails + 1)); }

# benchmark v2: instances from a preset, their baselines, the leaderboard, eval under another threshold
expect 0 "wrote 2 goals" "$bin" goals --config "$src/assets/tasks/robust.toml" --count 2 --seed 3 $coarse --out "$tmp/rset"
grep -q '"version": 3' "$tmp/rset/goal_0000.json" && grep -q '"noise_seed"' "$tmp/rset/goal_0000.json" ||
  { echo "FAIL: goals from robust.toml should write instances (version 3)"; fails=$((fails + 1)); }
expect 0 "oracle" "$bin" baseline --goals "$tmp/rset" --only open_loop,oracle,mpc --out "$tmp/rbase"
expect 2 "unknown baseline 'magic'" "$bin" baseline --goals "$tmp/rset" --only oracle,magic
expect 0 "\| rbase \| .* \|" "$bin" leaderboard "$tmp/rbase"
expect 2 "no baselines.json" "$bin" leaderboard "$tmp/rset"
sed 's/"yield_scale": [0-9.e-]*/"yield_scale": 40/' "$tmp/rset/goal_0000.json" >"$tmp/bad_instance.json"
expect 2 "instance.yield_scale = 40 is out of range" "$bin" baseline --goal "$tmp/bad_instance.json"
expect 0 "\"0.03\"" "$bin" eval --policy "$tmp/grun/best.safetensors" --goals "$tmp/gset" --set task.threshold=0.03 --json
# under the threshold 0.03 the success rate is the one at 0.03, which is at most the one at 0.06
python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); a=j["success_rate_at"]
assert j["threshold"] == 0.03 and j["success_rate"] == a["0.03"] <= a["0.06"], j' "$tmp/out" ||
  { echo "FAIL: eval --set task.threshold"; fails=$((fails + 1)); }
# an evaluation on a goal set gives the same result twice
"$bin" eval --policy "$tmp/grun/best.safetensors" --goals "$tmp/gset" --json >"$tmp/ev1" 2>/dev/null
"$bin" eval --policy "$tmp/grun/best.safetensors" --goals "$tmp/gset" --json >"$tmp/ev2" 2>/dev/null
cmp -s "$tmp/ev1" "$tmp/ev2" || { echo "FAIL: eval --goals twice differs"; fails=$((fails + 1)); }
# experiment --aggregate judges the held-out goals under --set
expect 0 "summary.csv" "$bin" experiment --algos sac --aggregate "$tmp/gagg" --test-goals "$tmp/gset" --set task.threshold=0.2
"$bin" eval --policy "$tmp/grun/best.safetensors" --goals "$tmp/gset" --set task.threshold=0.2 --json >"$tmp/ev02" 2>/dev/null
python3 -c 'import json,sys; a=json.load(open(sys.argv[1])); b=json.load(open(sys.argv[2]))
assert a["success_rate"] == b["success_rate"] and a["final_L"][0] == b["final_L"], (a, b)' \
  "$tmp/gagg/sac/seed_0/test_best.json" "$tmp/ev02" ||
  { echo "FAIL: experiment --aggregate --set should judge the held-out goals as eval --set does"; fails=$((fails + 1)); }
expect 2 "do not match" "$bin" experiment --algos sac --aggregate "$tmp/gagg" --test-goals "$tmp/gset" --set 'task.observation="planar"'

expect 2 "do not match" "$bin" eval --policy "$tmp/grun/best.safetensors" --goals "$tmp/gset" --set 'task.observation="planar"' --json

# action modes: one CSV column per action value
printf '0.5,1\n-1,0\n' >"$tmp/a2.csv"
expect 0 "steps" "$bin" rollout --actions "$tmp/a2.csv" --set 'task.action="linear_angular"' --out "$tmp/ro2"
head -1 "$tmp/ro2/trajectory.csv" | grep -q "action,angular_action,gripper_position,grip_angle" ||
  { echo "FAIL: angular rollout columns"; fails=$((fails + 1)); }
expect 2 "takes 1 column" "$bin" rollout --actions "$tmp/a2.csv" --out "$tmp/bad"
expect 2 "task.action" "$bin" config --set 'task.action="spin"'

# gui, headless
printf '0 jog_speed 0.5\n2 key_down left\n60 key_up left\n70 preview 0.02,8,3\n71 set_goal\n75 screenshot\n' >"$tmp/gui.txt"
expect 0 "frames per second" "$bin" gui --headless-frames 80 --size 640x400 --script "$tmp/gui.txt" --out "$tmp/gui"
[ -s "$tmp/gui/gui_000001.png" ] || { echo "FAIL: gui screenshots"; fails=$((fails + 1)); }
printf '0 key_down up\n20 key_up up\n25 screenshot\n' >"$tmp/turn.txt"
expect 0 "frames per second" "$bin" gui --headless-frames 30 --set 'task.action="linear_angular_compliance"' --script "$tmp/turn.txt" --out "$tmp/gui_turn"
expect 2 "needs --out" "$bin" gui --headless-frames 5
printf '0 dance\n' >"$tmp/badgui.txt"
expect 2 "badgui.txt:1" "$bin" gui --headless-frames 5 --script "$tmp/badgui.txt" --out "$tmp/gui2"
expect 2 "size" "$bin" gui --headless-frames 5 --size 0x0 --out "$tmp/gui2"
expect 0 "" "$bin" gui --headless-frames 3 --goal "$tmp/none.json" --out "$tmp/gui3"
grep -q "shown in the window" "$tmp/err" || { echo "FAIL: gui with a bad goal should report it and go on"; fails=$((fails + 1)); }
DISPLAY= WAYLAND_DISPLAY= expect 1 "no display" env -u DISPLAY -u WAYLAND_DISPLAY "$bin" gui

# shipped goals load with the default configuration
for g in "$src"/assets/goals/*.json; do
  expect 0 "" "$bin" rollout --actions "$tmp/a.csv" --goal "$g" --out "$tmp/rg"
done

# reliability: each case of the input campaign, refused with one line and exit 2 (or reported)
expect 2 "out of range \(0, 1000\]" "$bin" goal --sine 0.02,8,100000 --out "$tmp/long.json"
expect 2 "at most 25000" "$bin" goal --sine 0.02,8,900 --set sim.dt=0.001 --out "$tmp/long.json"
expect 2 "is a directory" "$bin" goal --sine 0.02,8,1 --out "$tmp"
mkdir -p "$tmp/adir"
expect 2 "is a directory" "$bin" config --config "$tmp/adir"
expect 2 "not a regular file" "$bin" config --config /dev/null
expect 1 "blew up" "$bin" goal --sine 0.02,8,3 --set sim.max_iterations=1 --set sim.dt=1 --out "$tmp/bu.json"
head -c 3000 /dev/urandom | tr '\n,' 'xy' >"$tmp/binary.csv"
printf '0,0\n%s\n' "$(head -c 200 /dev/urandom | tr -d '\n\0,')" >>"$tmp/binary.csv"
expect 2 "binary.csv" "$bin" curvature "$tmp/binary.csv"
LC_ALL=C grep -q '[^[:print:]]' "$tmp/err" && { echo "FAIL: curvature printed raw bytes on stderr"; fails=$((fails + 1)); }
printf '1e308,0\n-1e308,0\n1e308,1e308\n' >"$tmp/huge.csv"
expect 0 "^(4(\.0*)?|3\.9+[0-9]*)e-308$" "$bin" curvature "$tmp/huge.csv"
printf '0,0\n1e-200,0\n2e-200,1e-200\n' >"$tmp/tiny.csv"
expect 0 "e\+199" "$bin" curvature "$tmp/tiny.csv"
expect 2 "segment-length" "$bin" curvature "$tmp/huge.csv" --segment-length nan
expect 2 "seconds" "$bin" bench sim --seconds nan
expect 2 "no algorithm" "$bin" experiment --algos '' --out "$tmp/x"
"$bin" train --help | grep -q -- "--print-config" && { echo "FAIL: train --help names a --print-config"; fails=$((fails + 1)); }
expect 2 "travel_min" "$bin" config --set gripper.travel_min=0
expect 0 "" "$bin" config --set wire.length=0.15
seq 1500 | sed 's/.*/0/' >"$tmp/a1500.csv"
expect 2 "1500 rows.*task.episode_steps = 1000" "$bin" rollout --actions "$tmp/a1500.csv" --out "$tmp/bad"
expect 0 "1500 steps" "$bin" rollout --actions "$tmp/a1500.csv" --set task.episode_steps=1500 --out "$tmp/r1500"
expect 2 "already \(progress.csv\)" "$bin" train --algo sac --env pendulum --steps 300 $small --out "$tmp/run"
expect 0 "done" "$bin" train --algo sac --env pendulum --steps 200 $small --out "$tmp/run2"
mkdir -p "$tmp/run2/frames" && touch "$tmp/run2/frames/old.png"
expect 0 "done" "$bin" train --algo sac --env pendulum --steps 150 $small --out "$tmp/run2" --force
[ -e "$tmp/run2/frames/old.png" ] && { echo "FAIL: --force left the old run's frames"; fails=$((fails + 1)); }
[ "$(grep -c . "$tmp/run2/progress.csv")" = 2 ] || { echo "FAIL: --force kept old progress rows"; fails=$((fails + 1)); }
ln -sf "$tmp/victim.txt" "$tmp/run2/.lock" && echo keep >"$tmp/victim.txt"
expect 2 "lock" "$bin" train --resume "$tmp/run2" --steps 300
[ "$(cat "$tmp/victim.txt")" = keep ] || { echo "FAIL: the lock followed a symlink"; fails=$((fails + 1)); }
rm -f "$tmp/run2/.lock"
sed -i 's/^curvature = .*/curvature = [1e999]/' "$tmp/run2/config.toml"
expect 2 "config.toml.*goal" "$bin" train --resume "$tmp/run2" --steps 300
sed -i 's/^curvature = .*/curvature = []/; s/^seed = .*/seed = "-1"/' "$tmp/run2/config.toml"
expect 2 "run.seed" "$bin" train --resume "$tmp/run2" --steps 300
expect 2 "expects WIDTHxHEIGHT" "$bin" render --sine 0.02,8,1 --size 4294967936x480 --steps 2 --out "$tmp/bad"
printf '0 random 1e3\n' >"$tmp/rand.txt"
expect 2 "whole number" "$bin" gui --headless-frames 5 --script "$tmp/rand.txt" --out "$tmp/gui4"
mkdir -p "$tmp/agg/sac/seed_0"
printf 'env_steps,eval_return_mean,success\n100000000000000000000,1,0\n100000000000000032768,2,0\n' >"$tmp/agg/sac/seed_0/progress.csv"
# (step counts of 1e20 once made aggregation hang; no run counts past 2^53, so they are refused)
expect 2 "env_steps of data row 1" timeout 60 "$bin" experiment --aggregate "$tmp/agg" --algos sac
printf '0 load_goal %s\n' "$(printf 'x%.0s' $(seq 5000))" >"$tmp/longpath.txt"
expect 2 "at most 4096" "$bin" gui --headless-frames 5 --script "$tmp/longpath.txt" --out "$tmp/gui4"
printf '0 preview 0.02,8,100000\n' >"$tmp/longprev.txt"
expect 2 "longprev.txt:1.*duration" "$bin" gui --headless-frames 5 --script "$tmp/longprev.txt" --out "$tmp/gui4"
# a goal whose configuration holds a 30,000-character key: refused in the window, which goes on
python3 - "$tmp/g.json" "$tmp/longkey.json" <<'PY'
import json, sys
g = json.load(open(sys.argv[1])); g["config"]["x" * 30000] = 1
json.dump(g, open(sys.argv[2], "w"))
PY
expect 0 "" "$bin" gui --headless-frames 5 --goal "$tmp/longkey.json" --out "$tmp/gui5"
expect 2 "unknown configuration key 'xxx" "$bin" rollout --actions "$tmp/a.csv" --goal "$tmp/longkey.json" --out "$tmp/bad"
[ "$(wc -c <"$tmp/err")" -lt 400 ] || { echo "FAIL: the long key's message is $(wc -c <"$tmp/err") bytes"; fails=$((fails + 1)); }
sed 's/"curvature": \[/"curvature": [1e400,/' "$tmp/g.json" >"$tmp/big.json"
expect 2 "not valid JSON" "$bin" rollout --actions "$tmp/a.csv" --goal "$tmp/big.json" --out "$tmp/bad"

# contact: obstacles from the command line, bad ones refused naming the key
expect 2 "scene.pins\[2\].*radius" "$bin" rollout --sine 0.02,8,3 --set 'scene.pins=[0.05,-0.01,-0.002,0.3]' --out "$tmp/bad"
expect 2 "scene.pins\[0\].*overlaps" "$bin" rollout --sine 0.02,8,3 --set 'scene.pins=[0.05,0.0,0.001,0.3]' --out "$tmp/bad"
expect 2 "scene.pins.*finite|scene.pins.*nan" "$bin" rollout --sine 0.02,8,3 --set 'scene.pins=[0.05,nan,0.001,0.3]' --out "$tmp/bad"
expect 2 "4 per pin" "$bin" rollout --sine 0.02,8,3 --set 'scene.pins=[0.05,-0.01,0.001]' --out "$tmp/bad"
expect 2 "scene.boxes\[3\].*half height" "$bin" goal --sine 0.02,8,3 --set 'scene.boxes=[0.05,-0.02,0.01,-1,0,0.3]' --out "$tmp/bad.json"
expect 2 "scene.contact_distance" "$bin" rollout --sine 0.02,8,3 --set scene.contact_distance=0.01 --out "$tmp/bad"
[ ! -e "$tmp/bad.json" ] || { echo "FAIL: a refused goal left a file"; fails=$((fails + 1)); }
expect 0 "" "$bin" rollout --sine 0.03,8,2 --config "$src/assets/scenes/three_pins.toml" --out "$tmp/pins"
python3 - "$tmp/pins" <<'PY' || { echo "FAIL: contact columns"; fails=$((fails + 1)); }
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1] + "/trajectory.csv")))
assert all(f"contact{k}_{c}" in rows[0] for k in range(3) for c in ("fx", "fy", "gap")), rows[0].keys()
assert max(abs(float(r["contact0_fx"])) + abs(float(r["contact0_fy"])) for r in rows) > 1e-3
assert min(float(r[f"contact{k}_gap"]) for r in rows for k in range(3)) > 0
s = json.load(open(sys.argv[1] + "/summary.json"))
assert s["min_contact_gap"] > 0 and s["peak_contact_force"] > 0
PY
# (not in the sanitizer run: a benchmark of the contact code the Contact tests run there)
[ -n "$sanitizers" ] || expect 0 "3 pins" "$bin" bench sim --seconds 0.05

# a full disk: one line with the path and the errno text, exit 1, no temporary left (root only:
# a 16 KiB tmpfs; skipped where it cannot be mounted)
mkdir -p "$tmp/full"
if [ "$(id -u)" = 0 ] && mount -t tmpfs -o size=16k tmpfs "$tmp/full" 2>/dev/null; then
  head -c 12288 /dev/zero >"$tmp/full/filler"
  "$bin" goal --sine 0.02,8,1 --out "$tmp/full/g.json" >/dev/null 2>"$tmp/err"
  code=$?
  [ "$code" = 1 ] && grep -q "^ductile: .*full/g.json: write failed (No space left on device)$" "$tmp/err" &&
    [ "$(wc -l <"$tmp/err")" = 1 ] && [ -z "$(ls "$tmp/full" | grep -v '^filler$')" ] ||
    { echo "FAIL: full disk: exit $code, $(cat "$tmp/err"), left: $(ls "$tmp/full")"; fails=$((fails + 1)); }
  umount "$tmp/full"
fi

if [ "$fails" = 0 ]; then echo "cli_test: all passed"; else echo "cli_test: $fails failures"; fi
[ "$fails" = 0 ]
