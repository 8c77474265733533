#!/usr/bin/env bash
# The server's round trip against the raw transport and its throughput, in ROUNDS rounds that
# alternate a spin-mode and a wait-mode server (`torqued serve --model panda --workers 2` on a
# private instance): per server, `torquectl bench latency` (Panda RNEA, one configuration per
# request, 20 000 round trips, against iceoryx2 alone doing no computation: "echo") and
# `torquectl bench throughput` (batches of 4096, two in flight, 2 s; against the in-process
# engine on the same worker count). One JSON line per measurement, appended to OUT;
# `bench/tables.py OUT` prints the tables.
#
#   bench/server.sh ROUNDS OUT [BINDIR]      (BINDIR: a release build, default target/release)
set -euo pipefail
rounds=$1
out=$2
bin=${3:-target/release}
instance=bench_server_$$
[ -s "$out" ] || echo "{\"date\": \"$(date -u +%F)\", \"commit\": \"$(git rev-parse --short HEAD)\", \"machine\": \"$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')\", \"widest\": \"$(grep -m1 -o -w -E "avx512f" /proc/cpuinfo || grep -m1 -o -w "avx2" /proc/cpuinfo || echo none)\", \"cores\": $(nproc)}" > "$out"
for round in $(seq 1 "$rounds"); do
  for mode in spin wait; do
    "$bin/torqued" --instance "$instance" serve --model panda --mode "$mode" --workers 2 \
      > /dev/null 2>&1 &
    server=$!
    "$bin/torquectl" --instance "$instance" wait --seconds 30 > /dev/null
    latency=$("$bin/torquectl" --instance "$instance" bench latency --model panda --n 20000 \
      --no-uds --json | python3 -c 'import json, sys; d = json.load(sys.stdin)
for k in ("torqued", "echo", "in_process"): d[k].pop("histogram", None)
print(json.dumps(d))')
    throughput=$("$bin/torquectl" --instance "$instance" bench throughput --model panda \
      --batch 4096 --in-flight 2 --seconds 2 --json | python3 -c 'import json, sys; print(json.dumps(json.load(sys.stdin)))')
    kill -TERM "$server"
    wait "$server" || true
    echo "{\"round\": $round, \"mode\": \"$mode\", \"latency\": $latency}" >> "$out"
    echo "{\"round\": $round, \"mode\": \"$mode\", \"throughput\": $throughput}" >> "$out"
  done
done
"$bin/torqued" --instance "$instance" cleanup > /dev/null 2>&1 || true
echo "appended to $out; tables: bench/tables.py $out" >&2
