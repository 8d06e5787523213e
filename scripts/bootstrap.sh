#!/usr/bin/env bash
# ductile — set up a Debian 12 machine, build, and run the demo or the whole test suite.
#
#   scripts/bootstrap.sh demo   install what is missing, build Release, run the main job
#   scripts/bootstrap.sh test   install what is missing, build Release and a sanitizer build, run all tests
#   scripts/bootstrap.sh python [sb3]   the Python package into .venv (Debian's interpreter), with
#                                Gymnasium; with sb3 also stable-baselines3 and its Debian dependencies
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
mode=${1:-demo}
jobs=$(nproc 2>/dev/null || echo 2)

packages=(cmake g++ make pkg-config python3 libbox2d-dev libeigen3-dev libcli11-dev libtomlplusplus-dev
  nlohmann-json3-dev libgtest-dev libosmesa6-dev libstb-dev libimgui-dev libglfw3-dev
  python3-dev pybind11-dev python3-numpy python3-pytest python3-venv python3-pip python3-wheel)
# the PyTorch examples and their tests (OpenBLAS: Debian's torch otherwise runs on the reference BLAS)
# and the fuzzers (libFuzzer comes with clang)
# and rliable's dependencies from Debian (the statistics are checked against rliable, from PyPI)
# and a single-node Slurm for the Slurm launcher's test (scripts/slurm-local.sh)
# (the Python mode's stable-baselines3 needs torch, pandas and matplotlib; the video example
# imageio and ffmpeg)
if [ "$mode" = python ] && [ "${2:-}" = sb3 ]; then
  packages+=(python3-torch libopenblas0-pthread python3-pandas python3-matplotlib python3-cloudpickle
    python3-typing-extensions)
fi
if [ "$mode" = test ]; then
  packages+=(python3-torch python3-matplotlib python3-imageio ffmpeg libopenblas0-pthread clang libfuzzer-14-dev libclang-rt-14-dev
    python3-scipy python3-pandas python3-statsmodels python3-absl python3-cloudpickle python3-typing-extensions
    slurmctld slurmd slurm-client munge)
fi

install_missing() {
  local missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "installing: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

build() { # build DIR [cmake args...] [--target T]
  local dir=$1 target=()
  shift
  local args=()
  while [ $# -gt 0 ]; do
    if [ "$1" = --target ]; then target=(--target "$2"); shift 2; else args+=("$1"); shift; fi
  done
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release "${args[@]}" >/dev/null
  cmake --build "$dir" -j"$jobs" "${target[@]}"
}

# pinned PyPI packages Debian 12 lacks, installed without their dependencies (Debian's numpy, torch,
# cloudpickle, pandas, matplotlib and typing-extensions stay): Gymnasium 1.0.0 and
# stable-baselines3 2.4.1, the versions the tests run against
gymnasium_pins=(gymnasium==1.0.0 farama-notifications==0.0.4)
sb3_pins=(stable-baselines3==2.4.1)

# python_package VENV: the package into VENV, made with Debian's interpreter whatever python3 is
# first on PATH; the C++ module is built first in the foreground (its progress shown), then pip
# installs it from that build (build/pip, portable: DUCTILE_NATIVE=1 builds for this CPU only)
python_package() {
  local venv=$1
  [ -x "$venv/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$venv"
  local native=OFF
  [ "${DUCTILE_NATIVE:-0}" = 1 ] && native=ON
  echo "building the C++ module (build/pip, DUCTILE_NATIVE=$native)"
  cmake -S . -B build/pip -DCMAKE_BUILD_TYPE=Release -DDUCTILE_BUILD_TESTS=OFF -DDUCTILE_NATIVE=$native \
    -DPython_EXECUTABLE="$root/$venv/bin/python" >/dev/null
  cmake --build build/pip -j"$jobs" --target _ductile
  echo "installing the package into $venv"
  "$venv/bin/pip" install -q --no-build-isolation . >/dev/null
}

install_missing
case "$mode" in
  demo)
    build build
    if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
      exec ./build/ductile gui --goal assets/goals/bend_20mm.json
    fi
    out=out/demo
    echo "no display: running the headless demo instead (output in $out/)"
    mkdir -p "$out"
    ./build/ductile verify
    ./build/ductile goal --sine 0.02,8,3 --out "$out/goal.json"
    ./build/ductile rollout --sine 0.02,8,3 --goal "$out/goal.json" --out "$out/rollout"
    ./build/ductile render --sine 0.02,8,3 --goal "$out/goal.json" --steps 100 --every 5 --out "$out/frames"
    echo "demo: goal $out/goal.json, rollout $out/rollout/, frames $out/frames/"
    ;;
  python)
    python_package .venv
    .venv/bin/pip install -q --no-deps "${gymnasium_pins[@]}" >/dev/null
    [ "${2:-}" = sb3 ] && .venv/bin/pip install -q --no-deps "${sb3_pins[@]}" >/dev/null
    .venv/bin/python -c 'import ductile; print("ductile", ductile.__version__, "in .venv:", ductile.__file__)'
    echo "use it with .venv/bin/python (or: source .venv/bin/activate)"
    ;;
  test)
    start=$(date +%s)
    # each stage's start, in seconds since the start (where CI time goes: docs/results/ci_time.txt)
    stage() { echo "[test +$(($(date +%s) - start)) s] $*"; }
    stage "release build"
    build build
    stage "release ctest"
    (cd build && ctest --output-on-failure -j"$jobs")
    # the Python package as a user installs it (README), then the environment checks against it
    stage "python install and tests"
    rm -rf build/venv
    python_package build/venv
    # rliable 1.0.8 pins arch 5.3.0, which has no wheel for Python 3.11: arch 5.6.0 instead, both
    # without their dependencies (Debian's numpy, scipy, pandas and statsmodels stay)
    build/venv/bin/pip install -q --no-deps rliable==1.0.8 arch==5.6.0 >/dev/null
    # Gymnasium 1.0.0 and stable-baselines3 2.4.1, the real clients of the environments
    build/venv/bin/pip install -q --no-deps "${gymnasium_pins[@]}" "${sb3_pins[@]}" >/dev/null
    (cd build && env -u PYTHONPATH DUCTILE_EXPECT_INSTALLED=1 DUCTILE_REQUIRE_GYMNASIUM=1 DUCTILE_REQUIRE_SB3=1 \
      DUCTILE_EXE="$root/build/ductile" DUCTILE_SOURCE_DIR="$root" venv/bin/python -m pytest -q \
      -p no:cacheprovider "$root/tests/python/test_env.py" "$root/tests/python/test_installed.py" \
      "$root/tests/python/test_stats.py" "$root/tests/python/test_gymnasium_real.py" \
      "$root/tests/python/test_vector.py" "$root/tests/python/test_goal_env.py" "$root/tests/python/test_copies.py" \
      "$root/tests/python/test_sb3.py" "$root/tests/python/test_goal_sets.py" "$root/tests/python/test_video.py")
    # and the Gymnasium-facing tests once more under Gymnasium 0.29.1 (put before 1.0.0 on the path)
    build/venv/bin/pip install -q --no-deps --target build/gymnasium-0.29 gymnasium==0.29.1 >/dev/null
    (cd build && env PYTHONPATH="$root/build/gymnasium-0.29" DUCTILE_REQUIRE_GYMNASIUM=1 DUCTILE_REQUIRE_SB3=1 \
      DUCTILE_GYMNASIUM_VERSION=0.29.1 DUCTILE_EXE="$root/build/ductile" DUCTILE_SOURCE_DIR="$root" venv/bin/python -m pytest -q \
      -p no:cacheprovider "$root/tests/python/test_gymnasium_real.py" "$root/tests/python/test_goal_env.py" \
      "$root/tests/python/test_copies.py" "$root/tests/python/test_sb3.py")
    # the Slurm launcher on a real single-node Slurm started here (and stopped, also on failure);
    # if Slurm cannot start on this machine, slurm-local.sh says why and this stage fails
    stage "slurm"
    export DUCTILE_SLURM_DIR="$root/build/slurm-local"
    trap 'scripts/slurm-local.sh stop >/dev/null 2>&1 || true' EXIT
    scripts/slurm-local.sh start
    (eval "$(scripts/slurm-local.sh env)" && tests/slurm/slurm_test.sh build/ductile "$root")
    scripts/slurm-local.sh stop
    trap - EXIT
    # the same suite once more under AddressSanitizer and UndefinedBehaviorSanitizer, but for the
    # tests that repeat code others run under them too, over many goals or parameters (the release
    # run above runs them all): three baseline searches (Baseline.TheMonotonePushScriptReachesAPushGoal
    # and the Instance baselines run that code), the verification over ranges of length and yield
    # stress (Verify.AllChecksPassAtTheDefaults runs every check) and the OOD family's statistics
    # (the GoalFamily code of GoalFamily's tests, with other ranges); about 250 s under the sanitizers
    # and four more that repeat other tests' code over more cases: the known baseline cases (the
    # cli test runs open_loop, oracle and mpc under the sanitizers), the
    # bootstrap of every algorithm and the training on every action mode (the Learning, Trainer,
    # Her and ObsNormalizer tests train each algorithm), the goal family's ranges (GoalFamily's other tests)
    # and three long runs of the wire whose code the sanitizers see in shorter tests: random full-force
    # actions (every Wire and WireEnv test steps the same solver), push-pull cycles with cyclic
    # hardening (the Material tests' cyclic cases) and the wire winding on itself (SelfContact's
    # derivative and barrier tests); with DUCTILE_SANITIZED=1, the command-line test runs the
    # verification once and no `bench sim` (tests/app/cli/cli_test.sh)
    sanitizer_skip='^(Baseline\.(SineGoalsAreMoreThanOnePushDepth|TwoPhaseSearchFindsAKnownScript|NoMonotonePushReachesTheDefaultGoal)|Verify\.ChecksHoldOverTheRangesOfLengthAndYieldStress|ood_family|Instance\.BaselinesOnKnownCases|Learning\.NonTerminalTransitionsBootstrapInEveryAlgorithm|Trainer\.EveryAlgorithmTrainsOnEveryActionMode|GoalFamily\.SameSeedSameGoalAndTheRangesAreCovered|Wire\.RandomFullForceActionsNeverBlowUp|WireEnv\.PushPullCyclesHardenWithCyclicHardening|SelfContact\.TurningGripWindsTheWireOnItselfWithoutBlowUpAndTwiceTheSame)$'
    # (line tables only, -g1: enough for the sanitizers' stack traces, and less to compile and link)
    stage "sanitizer build"
    build build-asan -DDUCTILE_SANITIZE=ON -DDUCTILE_NATIVE=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
    stage "sanitizer ctest"
    (cd build-asan && DUCTILE_SANITIZED=1 DUCTILE_STRESS_STEPS=5000 DUCTILE_CONTACT_STEPS=400 DUCTILE_SIGNAL_STEPS=1000 ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
      LSAN_OPTIONS="suppressions=$root/tests/lsan.supp:print_suppressions=0" \
      ctest --output-on-failure -j"$jobs" -E "$sanitizer_skip")
    # the readers' fuzzers (tests/fuzz), each for a bounded time from the committed corpus, under
    # AddressSanitizer and UndefinedBehaviorSanitizer; a finding stops the run with its input
    # saved. Only with DUCTILE_FUZZ_SECONDS=N (N > 0): CI replays the committed corpus under the
    # sanitizers above (fuzz_corpus_*), and scripts/fuzz-campaign.sh runs the fuzzers at length
    fuzz_seconds=${DUCTILE_FUZZ_SECONDS:-0}
    case $fuzz_seconds in '' | *[!0-9]*) echo "DUCTILE_FUZZ_SECONDS must be a whole number" >&2; exit 2 ;; esac
    if [ "$fuzz_seconds" -gt 0 ]; then
      stage "fuzz build and runs"
      CC=clang CXX=clang++ build build-fuzz -DDUCTILE_FUZZ=ON -DDUCTILE_BUILD_TESTS=OFF -DDUCTILE_PYTHON=OFF \
        -DDUCTILE_NATIVE=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
        --target fuzz_all
      mkdir -p build-fuzz/findings
      targets=$(sed -n 's/^set(DUCTILE_FUZZ_TARGETS \(.*\))$/\1/p' CMakeLists.txt)
      [ -n "$targets" ] || { echo "no DUCTILE_FUZZ_TARGETS line in CMakeLists.txt" >&2; exit 1; }
      for target in $targets; do
        [ -x "build-fuzz/fuzz_$target" ] && [ -d "tests/fuzz/corpus/$target" ] ||
          { echo "fuzz_$target: no binary or no seed corpus tests/fuzz/corpus/$target" >&2; exit 1; }
        rm -rf "build-fuzz/corpus/$target" && mkdir -p "build-fuzz/corpus/$target"
        if ! UBSAN_OPTIONS=print_stacktrace=1 "build-fuzz/fuzz_$target" -max_total_time="$fuzz_seconds" -timeout=10 \
          -rss_limit_mb=4096 -print_final_stats=0 -artifact_prefix="build-fuzz/findings/${target}_" \
          "build-fuzz/corpus/$target" "tests/fuzz/corpus/$target" >"build-fuzz/fuzz_$target.log" 2>&1; then
          tail -40 "build-fuzz/fuzz_$target.log"
          echo "fuzz_$target found an input that fails (build-fuzz/findings/): add it to tests/fuzz/corpus/$target" >&2
          exit 1
        fi
        echo "fuzz_$target: $(grep -c . <(ls "build-fuzz/corpus/$target")) new inputs in ${fuzz_seconds} s, no finding"
      done
    fi
    echo "all tests passed in $(($(date +%s) - start)) s"
    ;;
  *)
    echo "usage: scripts/bootstrap.sh demo|test|python [sb3]" >&2
    exit 2
    ;;
esac
