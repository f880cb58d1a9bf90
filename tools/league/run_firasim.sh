#!/bin/bash
# Start FIRASim headless (Xvfb) in a private network namespace and run a command beside it.
# usage: run_firasim.sh [FIRASim flags, e.g. --5v5 --xlr8] -- cmd args...
#   default FIRASim flags: --headless   (always added)
# Everything (FIRASim, cmd) shares one netns with only 'lo', so multicast 224.0.0.1:10002
# stays on the machine; port 20011 (commands) is reachable on 127.0.0.1 inside.
# Exit status is the command's. FIRASim is killed when the command ends.
# Env: FIRASIM_BIN (default /opt/league/src/FIRASim/bin/FIRASim), FIRASIM_LOG (default /tmp/firasim.$$.log),
#      FIRASIM_WAIT seconds to wait before starting cmd (default 2)
set -euo pipefail
FLAGS=()
while [[ $# -gt 0 && "$1" != "--" ]]; do FLAGS+=("$1"); shift; done
[[ "${1:-}" == "--" ]] && shift
[[ $# -gt 0 ]] || { echo "usage: $0 [firasim flags] -- cmd args..." >&2; exit 2; }
export FIRASIM_BIN=${FIRASIM_BIN:-/opt/league/src/FIRASim/bin/FIRASim}
export FIRASIM_LOG=${FIRASIM_LOG:-/tmp/firasim.$$.log}
export FIRASIM_WAIT=${FIRASIM_WAIT:-2}
export FIRASIM_FLAGS="${FLAGS[*]:-}"
exec unshare -n bash -c '
  set -e
  ip link set lo up; ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo
  export QT_QPA_PLATFORM=${QT_QPA_PLATFORM:-xcb} LIBGL_ALWAYS_SOFTWARE=1
  setsid xvfb-run -a -s "-screen 0 1024x768x24" "$FIRASIM_BIN" --headless $FIRASIM_FLAGS >"$FIRASIM_LOG" 2>&1 &
  simpid=$!
  trap "kill -TERM -- -\$simpid 2>/dev/null; wait \$simpid 2>/dev/null" EXIT
  sleep "$FIRASIM_WAIT"
  kill -0 $simpid 2>/dev/null || { echo "FIRASim died, log: $FIRASIM_LOG" >&2; cat "$FIRASIM_LOG" >&2; exit 1; }
  set +e
  "$@"
' run_firasim "$@"
