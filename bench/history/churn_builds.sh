#!/bin/bash
# A 1 kHz Panda control loop (3000 calls) while bench/history/churn.sh brings 20 ur5 clients in and out
# (every third SIGKILLed mid-batch), against several builds in alternating rounds; spin-mode
# server, ordinary scheduling (the scenario of tests/tests/faults.rs). One JSON line per run.
#   MODE=spin|wait ROUNDS="1 2 3" bench/history/churn_builds.sh NAME=BINDIR ...   (from the repository root)
# BINDIR holds `torqued`, `load_client` and `crash_client` of one build.
MODE=${MODE:-spin}
ROUNDS=${ROUNDS:-1 2 3}
for round in $ROUNDS; do
  for build in "$@"; do
    name=${build%%=*}; dir=${build#*=}
    I=churn_${name}_${MODE}_$round
    RUST_LOG=warn "$dir/torqued" --instance $I serve --mode $MODE --model panda --model ur5 >/dev/null 2>&1 &
    srv=$!
    sleep 1.5
    "$dir/load_client" --instance $I --model panda --period-us 1000 --duration-ms 3000 > /tmp/churn_ctl.json &
    ctl=$!
    sleep 0.3
    out=$(mktemp -d)
    BIN="$dir" OUT="$out" bench/history/churn.sh $I 20
    wait $ctl
    others=$(cat "$out"/*.json | python3 -c "import json,sys; rs=[json.loads(l) for l in sys.stdin if l.strip()]; print(json.dumps({'clients': len(rs), 'calls': sum(r['calls'] for r in rs), 'configs': sum(r['configs'] for r in rs), 'errors': sum(sum(r['errors'].values()) for r in rs), 'mismatches': sum(r['mismatches'] for r in rs)}))")
    rm -r "$out"
    echo "{\"build\": \"$name\", \"mode\": \"$MODE\", \"round\": $round, \"control\": $(cat /tmp/churn_ctl.json), \"others\": $others}"
    kill $srv; wait $srv 2>/dev/null
  done
done
