#!/bin/bash
# Rounds of bench/history/fifty_clients.sh with and without SCHED_FIFO: "fifo" starts the server with
# --realtime-priority 50 and runs the control loop under `chrt -f 60`; "plain" neither.
# Needs root or CAP_SYS_NICE, and `cargo build --release`. Prints one JSON line per run.
#   MODE=wait|spin ROUNDS="1 2 3" bench/history/fifty_clients_fifo.sh   (from the repository root)
MODE=${MODE:-wait}
ROUNDS=${ROUNDS:-1 2 3}
for round in $ROUNDS; do
  for variant in plain fifo; do
    I=fifty_${MODE}_${round}_$variant
    if [ $variant = fifo ]; then extra="--realtime-priority 50"; prefix="chrt -f 60"; else extra=""; prefix=""; fi
    RUST_LOG=warn ./target/release/torqued --instance $I serve --mode $MODE --model panda --model ur5 $extra >/dev/null 2>&1 &
    srv=$!
    sleep 1.5
    out=$(CONTROL_PREFIX="$prefix" bench/history/fifty_clients.sh $I 2>&1)
    echo "{\"mode\": \"$MODE\", \"round\": $round, \"variant\": \"$variant\", \"control\": $(echo "$out" | head -1), \"others\": \"$(echo "$out" | tail -1)\"}"
    kill $srv; wait $srv 2>/dev/null
  done
done
