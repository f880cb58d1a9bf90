#!/bin/bash
# A league match against the real FIRASim: robosoc referee and two robosoc play --fira clients on
# the league's default addresses. Run it inside FIRASim's namespace:
#   tools/league/run_firasim.sh -- tools/league/match.sh OUT HALF_S [blue] [yellow] [blue's play args...]
# Extra arguments go to the blue team only (a configuration for one team's strategy is refused by
# another's); $YELLOW_ARGS, split on spaces, go to the yellow team. The referee's summary goes
# to OUT/referee.json, each client's to OUT/{blue,yellow}.json, the
# logs to OUT/*.mcap. FIRASim is stopped when the referee blows full time, so the clients see
# silence and print their summaries.
set -u
R=${ROBOSOC:-target/release/robosoc}
OUT=$1; HALF=$2; B=${3:-stbc}; Y=${4:-chaser}; shift $(( $# < 4 ? $# : 4 ))
mkdir -p "$OUT"
"$R" play --fira --team blue --strategy "$B" --vssref --quit-after-silence 3 --log "$OUT/blue.mcap" --json "$@" > "$OUT/blue.json" 2> "$OUT/blue.err" &
BP=$!
"$R" play --fira --team yellow --strategy "$Y" --vssref --quit-after-silence 3 --log "$OUT/yellow.mcap" --json ${YELLOW_ARGS:-} > "$OUT/yellow.json" 2> "$OUT/yellow.err" &
YP=$!
sleep 0.5
"$R" referee --half "$HALF" --halves 2 --log "$OUT/referee.mcap" --json > "$OUT/referee.json" 2> "$OUT/referee.err"
pkill -f "bin/FIRASim"
wait $BP $YP 2>/dev/null
