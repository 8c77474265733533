#!/bin/bash
# 50 clients connecting at once, running briefly and leaving, while a 1 kHz control loop runs.
# Needs the test binaries (cargo build --release) and a server on INSTANCE serving panda and ur5.
# usage: bench/history/fifty_clients.sh INSTANCE   (run from the repository root)
# CONTROL_PREFIX runs the control loop under another command, e.g. CONTROL_PREFIX="chrt -f 60"
# for SCHED_FIFO (with a server started with --realtime-priority). BIN: where load_client is
# (default ./target/release). CONTROL_ARGS: more load_client arguments for the control loop,
# e.g. CONTROL_ARGS="--polling busy".
I=$1
BIN=${BIN:-./target/release}
${CONTROL_PREFIX:-} $BIN/load_client --instance $I --model panda --period-us 1000 --duration-ms 4000 ${CONTROL_ARGS:-} > /tmp/ctl50.json &
ctl=$!
sleep 0.5
for k in $(seq 1 50); do
  $BIN/load_client --instance $I --model ur5 --period-us 2000 --batch 500 --batch-every 4 --duration-ms 300 > /tmp/c50_$k.json &
done
wait
cat /tmp/ctl50.json
python3 -c "
import json
rs=[json.load(open(f'/tmp/c50_{k}.json')) for k in range(1,51)]
print('50 clients: calls', sum(r['calls'] for r in rs), 'errors', sum(sum(r['errors'].values()) for r in rs), 'mismatches', sum(r['mismatches'] for r in rs), 'worst', max(r['max_us'] for r in rs))"
