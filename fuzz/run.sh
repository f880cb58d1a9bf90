#!/usr/bin/env bash
# Fuzzes every decoder a file or a peer feeds, each for a bounded time (default 60 s), starting
# from the committed seed corpus (fuzz/seeds/TARGET) and keeping what it finds in
# fuzz/corpus/TARGET. Prints one line per target: executions, coverage, crashes.
# Needs a nightly toolchain and cargo-fuzz: rustup toolchain install nightly; cargo install cargo-fuzz
# Usage: bash fuzz/run.sh [SECONDS] [TARGET...]
# FUZZ_BUILD="--dev -s none" builds faster (CI's short run); the default, "-O", is
# optimised with AddressSanitizer, for the long runs in BENCHMARKS.md.
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(cargo +nightly fuzz list)
fi
build=(${FUZZ_BUILD:--O})
cargo +nightly fuzz build "${build[@]}"
status=0
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "seeds/$t"
  log="$(mktemp)"
  if cargo +nightly fuzz run "${build[@]}" "$t" "corpus/$t" "seeds/$t" -- \
      -max_total_time="$secs" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 >"$log" 2>&1; then
    result=ok
  else
    result=CRASH
    status=1
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  echo "fuzz $t: $result, $execs executions in ${secs} s, coverage $cov edges"
  if [ "$result" = CRASH ]; then
    grep -E 'panicked|ERROR|SUMMARY|artifact' "$log" | head -20
  fi
  rm -f "$log"
done
exit $status
