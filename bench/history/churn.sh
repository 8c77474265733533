#!/bin/bash
# Clients coming and going on a running instance, for watching the server (perf, a control
# loop) while they do: every third one SIGKILLed with a 50 000-configuration batch in flight.
# Needs the test binaries (cargo build --release). Run from the repository root.
# usage: churn.sh INSTANCE N   (BIN: where the binaries are, default ./target/release)
I=$1; N=${2:-20}
BIN=${BIN:-./target/release}
# OUT: a directory for the surviving clients' JSON summaries (default: discarded).
OUT=${OUT:-}
for k in $(seq 1 $N); do
  if [ $((k % 3)) -eq 2 ]; then
    ($BIN/crash_client $I ur5 50000 1 >/dev/null & p=$!; sleep 0.05; kill -9 $p) 
  else
    dest=/dev/null; [ -n "$OUT" ] && dest=$OUT/client_$k.json
    $BIN/load_client --instance $I --model ur5 --period-us 2000 --batch 2000 --batch-every 4 --duration-ms 150 >"$dest" &
  fi
  sleep 0.1
done
wait
