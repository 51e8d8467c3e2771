#!/usr/bin/env bash
# A longer fuzz campaign, one libFuzzer target at a time at the lowest priority: each target
# runs until it reaches RUNS executions or SECONDS seconds, from the committed seeds and what
# earlier campaigns found (kept in WORK/<target>, outside the source tree). Prints, per target,
# libFuzzer's final counts (executions and exec/s); a crash, leak, timeout or out-of-memory
# input is kept as WORK/<target>-crash-... (add it to tests/fuzz/corpus/<target>/ once fixed).
# Usage: tests/fuzz/campaign.sh WORK SECONDS [TARGET...]   (default: every target)
#        RUNS=10000000 by default; build the fuzz preset first (tests/fuzz/run.sh does).
set -uo pipefail
cd "$(dirname "$0")/../.."
work=$1
seconds=$2
shift 2
runs=${RUNS:-10000000}
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for corpus in tests/fuzz/corpus/*/; do targets+=("$(basename "$corpus")"); done
fi
mkdir -p "$work"
for target in "${targets[@]}"; do
  mkdir -p "$work/$target"
  cp -n tests/fuzz/corpus/"$target"/* "$work/$target/"
  nice -n 19 build/fuzz/tests/fuzz/fuzz_"$target" -runs="$runs" -max_total_time="$seconds" \
    -rss_limit_mb=1536 -timeout=10 -print_final_stats=1 -artifact_prefix="$work/$target-" \
    "$work/$target" >"$work/$target.log" 2>&1
  status=$?
  executions=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/$target.log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$work/$target.log")
  found=$(grep -o "Test unit written to .*" "$work/$target.log" || true)
  echo "$target: exit $status, ${executions:-?} executions, ${rate:-?} exec/s${found:+; $found}"
done
