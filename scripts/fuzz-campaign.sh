#!/usr/bin/env bash
# ductile — a fuzzing campaign: every libFuzzer target of tests/fuzz for SECONDS each (as many at
# once as there are cores), under AddressSanitizer and UndefinedBehaviorSanitizer, from the
# committed corpus. Writes OUT/summary.txt (per target: runs, time, coverage, corpus, findings),
# keeps each target's log in OUT/, and with --merge adds the new inputs that raise coverage to
# tests/fuzz/corpus/TARGET (libFuzzer's -merge=1). Exits 1 if any target found a failing input
# (saved as OUT/findings/TARGET_*).
#
#   [FUZZ_JOBS=N] scripts/fuzz-campaign.sh [--merge] SECONDS [OUT]        (OUT: build-fuzz/campaign)
set -euo pipefail
cd "$(dirname "$0")/.."
merge=0
if [ "${1:-}" = --merge ]; then merge=1; shift; fi
seconds=${1:?usage: scripts/fuzz-campaign.sh [--merge] SECONDS [OUT]}
out=${2:-build-fuzz/campaign}
case $seconds in '' | *[!0-9]*) echo "fuzz-campaign: SECONDS must be a whole number" >&2; exit 2 ;; esac
jobs=${FUZZ_JOBS:-$(nproc 2>/dev/null || echo 2)}  # targets at once (FUZZ_JOBS)
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)  # what the fuzzers are built from

CC=clang CXX=clang++ cmake -S . -B build-fuzz -DDUCTILE_FUZZ=ON -DDUCTILE_BUILD_TESTS=OFF -DDUCTILE_PYTHON=OFF \
  -DDUCTILE_NATIVE=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" >/dev/null
cmake --build build-fuzz --target fuzz_all -j"$jobs" >/dev/null
targets=$(sed -n 's/^set(DUCTILE_FUZZ_TARGETS \(.*\))$/\1/p' CMakeLists.txt)
rm -rf "$out" && mkdir -p "$out/findings"

run_one() { # TARGET: SECONDS of fuzzing into OUT/corpus/TARGET, then a status line in OUT/TARGET.status
  local t=$1 status=0
  mkdir -p "$out/corpus/$t"
  UBSAN_OPTIONS=print_stacktrace=1 "build-fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
    -print_final_stats=1 -artifact_prefix="$out/findings/${t}_" "$out/corpus/$t" "tests/fuzz/corpus/$t" \
    >"$out/$t.log" 2>&1 || status=$?
  echo "$status" >"$out/$t.status"
}

start=$(date +%s)
running=0
for t in $targets; do
  run_one "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then wait -n || true; running=$((running - 1)); fi
done
wait

failed=0
{
  echo "# fuzz campaign: scripts/fuzz-campaign.sh $seconds, $(date -u +%Y-%m-%d), commit $commit"
  echo "# $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')), ASan + UBSan, from tests/fuzz/corpus"
  printf "%-12s %10s %8s %10s %6s %6s %12s %9s\n" target runs seconds runs/s cov ft corpus_added findings
  for t in $targets; do
    log="$out/$t.log"
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    secs=$(sed -n 's/.*Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
    ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
    added=$(find "$out/corpus/$t" -type f | wc -l)
    found=$(find "$out/findings" -name "${t}_*" -type f | wc -l)
    status=$(cat "$out/$t.status")
    [ "$status" = 0 ] && [ "$found" = 0 ] || failed=1
    rate=$(( ${runs:-0} / (${secs:-1} > 0 ? ${secs:-1} : 1) ))
    printf "%-12s %10s %8s %10s %6s %6s %12s %9s\n" "$t" "${runs:-?}" "${secs:-?}" "$rate" "${cov:-?}" "${ft:-?}" "$added" "$found"
  done
  echo "# wall time $(($(date +%s) - start)) s; findings: $([ $failed = 0 ] && echo none || echo "see $out/findings")"
} | tee "$out/summary.txt"

if [ "$merge" = 1 ] && [ "$failed" = 0 ]; then
  for t in $targets; do
    before=$(find "tests/fuzz/corpus/$t" -type f | wc -l)
    "build-fuzz/fuzz_$t" -merge=1 -timeout=10 -rss_limit_mb=4096 "tests/fuzz/corpus/$t" "$out/corpus/$t" >"$out/$t.merge.log" 2>&1
    echo "merged $t: $before -> $(find "tests/fuzz/corpus/$t" -type f | wc -l) inputs" | tee -a "$out/summary.txt"
  done
fi
exit "$failed"
