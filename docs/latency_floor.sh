#!/bin/bash
# What the machine itself allows a real-time control loop during docs/fifty_clients.sh's burst
# of 50 clients (server at --realtime-priority 50, control loop under `chrt -f 60`), in
# alternating rounds of three variants, one JSON line per run:
#   wait-spin:  server --mode wait, control loop with the library's default waiting
#               (spin 200 µs, yield, then sleep)
#   spin-busy:  server --mode spin, control loop with --polling busy (no thread of the round
#               trip ever sleeps)
#   cyclictest: no control loop; cyclictest (rt-tests) at SCHED_FIFO 60 on each core, 1 ms
#               interval: the kernel's own wake-up latency in the same burst, in µs
# Needs root (or CAP_SYS_NICE), cyclictest (`apt-get install rt-tests`) and
# `cargo build --release`. From the repository root:
#   ROUNDS="1 2 3" docs/latency_floor.sh
ROUNDS=${ROUNDS:-1 2 3}
BIN=./target/release
for round in $ROUNDS; do
  for variant in wait-spin spin-busy cyclictest; do
    I=floor_${round}_$variant
    case $variant in
      spin-busy) mode=spin; control="--polling busy" ;;
      *) mode=wait; control="" ;;
    esac
    RUST_LOG=warn $BIN/torqued --instance $I serve --mode $mode --model panda --model ur5 --realtime-priority 50 >/dev/null 2>&1 &
    srv=$!
    sleep 1.5
    if [ $variant = cyclictest ]; then
      cyclictest -m -p 60 -t 2 -a 0,1 -i 1000 -D 4 -q > /tmp/floor_cyc.txt 2>&1 &
      cyc=$!
      sleep 0.5
      pids=""
      for k in $(seq 1 50); do
        $BIN/load_client --instance $I --model ur5 --period-us 2000 --batch 500 --batch-every 4 --duration-ms 300 > /dev/null &
        pids="$pids $!"
      done
      wait $pids
      wait $cyc
      worst=$(grep '^T:' /tmp/floor_cyc.txt | sed 's/.*Max: *//' | tr '\n' ',' | sed 's/,$//')
      echo "{\"round\": $round, \"variant\": \"$variant\", \"cyclictest_max_us\": [$worst]}"
    else
      out=$(BIN=$BIN CONTROL_PREFIX="chrt -f 60" CONTROL_ARGS="$control" docs/fifty_clients.sh $I 2>&1)
      echo "{\"round\": $round, \"variant\": \"$variant\", \"control\": $(echo "$out" | head -1), \"others\": \"$(echo "$out" | tail -1)\"}"
    fi
    kill $srv; wait $srv 2>/dev/null
  done
done
