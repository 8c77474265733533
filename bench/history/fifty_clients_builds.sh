#!/bin/bash
# bench/history/fifty_clients.sh against several builds in alternating rounds, with and without
# SCHED_FIFO ("fifo": server --realtime-priority 50, control loop under `chrt -f 60`; needs root
# or CAP_SYS_NICE). Each build's server is queried by its own load_client. One JSON line per run.
#   MODE=wait|spin ROUNDS="1 2 3" VARIANTS="plain fifo" bench/history/fifty_clients_builds.sh NAME=BINDIR ...
# BINDIR holds `torqued` and `load_client` of one build (e.g. target/release). From the
# repository root.
MODE=${MODE:-wait}
ROUNDS=${ROUNDS:-1 2 3}
VARIANTS=${VARIANTS:-plain fifo}
for round in $ROUNDS; do
  for build in "$@"; do
    name=${build%%=*}; dir=${build#*=}
    for variant in $VARIANTS; do
      I=fifty_${name}_${MODE}_${round}_$variant
      if [ $variant = fifo ]; then extra="--realtime-priority 50"; prefix="chrt -f 60"; else extra=""; prefix=""; fi
      RUST_LOG=warn "$dir/torqued" --instance $I serve --mode $MODE --model panda --model ur5 $extra >/dev/null 2>&1 &
      srv=$!
      sleep 1.5
      out=$(BIN="$dir" CONTROL_PREFIX="$prefix" bench/history/fifty_clients.sh $I 2>&1)
      echo "{\"build\": \"$name\", \"mode\": \"$MODE\", \"round\": $round, \"variant\": \"$variant\", \"control\": $(echo "$out" | head -1), \"others\": \"$(echo "$out" | tail -1)\"}"
      kill $srv; wait $srv 2>/dev/null
    done
  done
done
