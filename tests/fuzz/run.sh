#!/usr/bin/env bash
# The test command's fuzz step: builds the libFuzzer binaries (preset fuzz: clang,
# -fsanitize=fuzzer,address,undefined) and runs each one over its committed corpus and RUNS new
# inputs from a fixed seed. Each target works on a copy of its corpus in a temporary folder
# (libFuzzer adds what it finds to its first folder), so the source tree is never written; a
# crashing input is kept in build/fuzz/artifacts/ and the step fails naming it.
# Usage: tests/fuzz/run.sh [RUNS]   (default 4000)
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-4000}
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz --target fuzz_all -j "$(nproc)"

bin=build/fuzz/tests/fuzz
artifacts=build/fuzz/artifacts
mkdir -p "$artifacts"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for corpus in tests/fuzz/corpus/*/; do
  target=$(basename "$corpus")
  mkdir "$work/$target"
  cp "$corpus"* "$work/$target/"
  # 1.5 GB is the issue's memory ceiling for any input; 10 s for one input is a hang.
  if ! "$bin/fuzz_$target" -runs="$runs" -seed=1 -rss_limit_mb=1536 -timeout=10 \
      -artifact_prefix="$artifacts/$target-" "$work/$target" >"$work/$target.log" 2>&1; then
    tail -n 40 "$work/$target.log"
    echo "tests/fuzz/run.sh: fuzz_$target failed; its input is in $artifacts/" >&2
    exit 1
  fi
  echo "fuzz_$target: $(grep -c . <(ls "$corpus")) seeds, $(grep -o 'Done [0-9]* runs in [0-9]* second(s)' "$work/$target.log")"
done
