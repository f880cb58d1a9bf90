#!/usr/bin/env bash
# The trajectory hashes of a fixed table of runs, to show that a refactor changed no behaviour:
#   tools/hashes/run.sh target/release/robosoc            # print the table
#   tools/hashes/run.sh target/release/robosoc --check    # compare with tools/hashes/expected.tsv
# Each row: a name, the hash of the ground-truth trajectories (`trajectory_hash`, the same seed
# gives the same hash) and the command that made it. The table was recorded on main before the
# application was split into crates (issue 15) and must stay identical.
set -euo pipefail
bin=${1:?usage: run.sh ROBOSOC_BINARY [--check]}
mode=${2:-print}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

hash_of_match() { "$bin" match "$@" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["trajectory_hash"])'; }
hash_of_log() { "$bin" log info "$1" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["trajectory_hash"])'; }

rows=()
row() { rows+=("$1"$'\t'"$2"$'\t'"$3"); }
for field in vsss-3v3 vsss-5v5; do
  for seed in 1 2 3 4 5; do
    args="--field $field --seed $seed --duration 60"
    # shellcheck disable=SC2086
    row "match-$field-seed$seed" "$(hash_of_match $args)" "match $args"
  done
done
args="--vision camera --seed 2 --duration 30"
# shellcheck disable=SC2086
row "match-camera-seed2" "$(hash_of_match $args)" "match $args"
args="--home stbc --seed 3 --duration 60"
# shellcheck disable=SC2086
row "match-home-stbc" "$(hash_of_match $args)" "match $args"
args="--controller tta --seed 4 --duration 60"
# shellcheck disable=SC2086
row "match-controller-tta" "$(hash_of_match $args)" "match $args"
args="--home stbc --away stbc --controller tta --field vsss-5v5 --seed 6 --duration 60"
# shellcheck disable=SC2086
row "match-stbc-stbc-tta-5v5" "$(hash_of_match $args)" "match $args"
# Unicast ports of our own, so parallel runs and other tests do not hear each other.
# The thesis's referee, kept as a named rule set: the same match as before VSSReferee's rules
# became the default (this hash is the old match-vsss-3v3-seed1's).
printf '[referee]\nrules = "thesis"\nstuck_time = 10.0\n' > "$tmp/thesis.toml"
args="--field vsss-3v3 --seed 1 --duration 60 --config THESIS"
row "match-thesis-rules-seed1" "$(hash_of_match ${args/THESIS/$tmp/thesis.toml})" "match $args"
args="--fira --fast --blue stbc --yellow chaser --seed 5 --duration 60 --vision-addr 127.0.0.1:47702 --command-addr 127.0.0.1:47711"
# shellcheck disable=SC2086
"$bin" sim serve $args --log "$tmp/serve.mcap" --json >/dev/null
row "sim-serve-fira-fast" "$(hash_of_log "$tmp/serve.mcap")" "sim serve $args --log FILE"
args="--fira --fast --blue chaser --yellow stbc --noise-mm 2 --noise-deg 1 --kickoff-jitter-mm 30 --seed 9 --duration 60 --vision-addr 127.0.0.1:47702 --command-addr 127.0.0.1:47711"
# shellcheck disable=SC2086
"$bin" sim serve $args --log "$tmp/serve2.mcap" --json >/dev/null
row "sim-serve-fira-fast-noisy" "$(hash_of_log "$tmp/serve2.mcap")" "sim serve $args --log FILE"

printf '%s\n' "${rows[@]}" > "$tmp/got.tsv"
if [ "$mode" = "--check" ]; then
  if diff -u "$here/expected.tsv" "$tmp/got.tsv"; then
    echo "trajectory hashes: all ${#rows[@]} identical to tools/hashes/expected.tsv"
  else
    echo "error: trajectory hashes differ from tools/hashes/expected.tsv (above)" >&2
    exit 1
  fi
else
  cat "$tmp/got.tsv"
fi
