#!/bin/bash
# What 50 clients coming and going cost a real-time control loop, against the same 50 clients
# staying connected, and what the machine itself allows in each case. Alternating rounds of
# five variants, server at --realtime-priority 50 (--mode wait unless said), one JSON line per run:
#   churn:       bench/history/fifty_clients.sh: the control loop (1 kHz, `chrt -f 60`, 4 s) runs while
#                50 clients connect at once, run 300 ms (ur5, a batch of 500 every 4th call)
#                and exit
#   steady:      the same 50 clients, started 1.5 s before the control loop and running past
#                its end (3 s): the same load, no client connecting or leaving while it runs
#   churn-spin:  churn with the server in --mode spin and the control loop busy-polling
#                (--polling busy): no thread of the round trip sleeps, but a SCHED_FIFO thread
#                that never sleeps is stopped by the kernel's real-time throttling (servers
#                from 2026-12-17 on refuse this unless the throttling is off; not run unless
#                named in VARIANTS)
#   churn-cyc, steady-cyc: the same loads with cyclictest (rt-tests; SCHED_FIFO 60 on each
#                core, 1 ms interval) instead of the control loop: the kernel's own wake-up
#                latency under that load, in µs
# Each build (NAME=BINDIR: a directory with `torqued` and `load_client`, e.g.
# target/release) in turn within a round. Needs root (or CAP_SYS_NICE), cyclictest
# (`apt-get install rt-tests`) and `cargo build --release`. From the repository root:
#   ROUNDS="1 2 3" bench/history/churn_cost.sh before=OTHER/target/release now=target/release
ROUNDS=${ROUNDS:-1 2 3}
VARIANTS=${VARIANTS:-churn steady churn-cyc steady-cyc}
[ $# -gt 0 ] || set -- now=./target/release
others() {
  # $1 instance, $2 duration (ms): 50 clients in the background; their pids in $pids
  pids=""
  for k in $(seq 1 50); do
    $BIN/load_client --instance $1 --model ur5 --period-us 2000 --batch 500 --batch-every 4 --duration-ms $2 > /tmp/churn_cost_$k.json &
    pids="$pids $!"
  done
}
summary() {
  python3 -c "
import json
rs=[json.load(open(f'/tmp/churn_cost_{k}.json')) for k in range(1,51)]
print(json.dumps({'calls': sum(r['calls'] for r in rs), 'errors': sum(sum(r['errors'].values()) for r in rs), 'mismatches': sum(r['mismatches'] for r in rs)}))"
}
cyclic() {
  cyclictest -m -p 60 -t 2 -a 0,1 -i 1000 -D $1 -q 2>&1 | grep '^T:' | sed 's/.*Max: *//' | tr '\n' ',' | sed 's/,$//'
}
for round in $ROUNDS; do
  for build in "$@"; do
  name=${build%%=*}; BIN=${build#*=}
  for variant in $VARIANTS; do
    I=cost_${name}_${round}_$variant
    mode=wait; [ $variant = churn-spin ] && mode=spin
    RUST_LOG=warn $BIN/torqued --instance $I serve --mode $mode --model panda --model ur5 --realtime-priority 50 >/dev/null 2>&1 &
    srv=$!
    sleep 1.5
    case $variant in
      churn|churn-spin)
        control=""; [ $variant = churn-spin ] && control="--polling busy"
        out=$(BIN=$BIN CONTROL_PREFIX="chrt -f 60" CONTROL_ARGS="$control" bench/history/fifty_clients.sh $I 2>&1)
        result="\"control\": $(echo "$out" | head -1), \"others\": \"$(echo "$out" | tail -1)\"" ;;
      steady)
        others $I 5000
        sleep 1.5
        control=$(chrt -f 60 $BIN/load_client --instance $I --model panda --period-us 1000 --duration-ms 3000)
        wait $pids
        result="\"control\": $control, \"others\": $(summary)" ;;
      churn-cyc)
        (sleep 0.5; others $I 300; wait $pids) &
        load=$!
        worst=$(cyclic 4)
        wait $load
        result="\"cyclictest_max_us\": [$worst]" ;;
      steady-cyc)
        others $I 5000
        sleep 1.5
        worst=$(cyclic 3)
        wait $pids
        result="\"cyclictest_max_us\": [$worst]" ;;
    esac
    echo "{\"build\": \"$name\", \"round\": $round, \"variant\": \"$variant\", $result}"
    kill $srv; wait $srv 2>/dev/null
  done
  done
done
