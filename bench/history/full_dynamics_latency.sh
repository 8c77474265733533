#!/usr/bin/env bash
# Round trips of inverse dynamics, the mass matrix and forward dynamics through a running
# server, in alternating rounds, each with its echo floor and in-process call measured in the
# same run. Prints one JSON line per measurement.
#
#   bench/history/full_dynamics_latency.sh ROUNDS INSTANCE [N] [BINDIR]
#
# Start the server first, e.g. `target/release/torqued --instance I --model panda`.
set -euo pipefail
rounds=$1
instance=$2
n=${3:-20000}
bin=${4:-target/release}
for round in $(seq 1 "$rounds"); do
  for op in rnea mass-matrix forward; do
    "$bin/torquectl" --instance "$instance" bench latency --model panda --op "$op" --n "$n" \
      --no-uds --json | python3 -c "import json,sys; d=json.load(sys.stdin); print(json.dumps({'round': $round, 'op': d['op'], 'torqued_p50_us': d['torqued']['p50_us'], 'torqued_p99_us': d['torqued']['p99_us'], 'echo_p50_us': d['echo']['p50_us'], 'in_process_p50_us': d['in_process']['p50_us']}))"
  done
done
