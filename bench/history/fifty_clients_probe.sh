#!/bin/bash
# The 50 clients of bench/history/fifty_clients.sh against a server under --realtime-priority 50, with
# no control loop but tests/src/bin/gap_probe.rs under `chrt -f 60` on each core in turn (60:
# the control loop's priority in bench/history/fifty_clients_fifo.sh): the gaps a thread that nothing on
# the machine outranks still sees during the burst. Then the same probe on an idle machine.
# Needs root or CAP_SYS_NICE and `cargo build --release`. One JSON line per run.
#   ROUNDS="1 2" bench/history/fifty_clients_probe.sh   (from the repository root)
ROUNDS=${ROUNDS:-1 2}
for round in $ROUNDS; do
  for cpu in 0 1; do
    I=probe_${round}_$cpu
    RUST_LOG=warn ./target/release/torqued --instance $I serve --mode wait --model panda --model ur5 --realtime-priority 50 >/dev/null 2>&1 &
    srv=$!
    sleep 1.5
    chrt -f 60 taskset -c $cpu ./target/release/gap_probe --seconds 2.5 > /tmp/probe_$I.json &
    probe=$!
    sleep 0.3
    pids=""
    for k in $(seq 1 50); do
      ./target/release/load_client --instance $I --model ur5 --period-us 2000 --batch 500 --batch-every 4 --duration-ms 300 > /dev/null &
      pids="$pids $!"
    done
    wait $pids
    wait $probe
    echo "{\"round\": $round, \"cpu\": $cpu, \"load\": \"50 clients\", \"probe\": $(cat /tmp/probe_$I.json)}"
    kill $srv; wait $srv 2>/dev/null
    echo "{\"round\": $round, \"cpu\": $cpu, \"load\": \"idle\", \"probe\": $(chrt -f 60 taskset -c $cpu ./target/release/gap_probe --seconds 2.5)}"
  done
done
