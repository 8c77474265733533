#!/usr/bin/env bash
# One configuration's round trip from the C client against the Rust client's, in the same run:
# one server (`torqued serve --model MODEL --mode MODE --workers 2` on a private instance), then
# ROUNDS rounds that alternate `torquectl bench latency` (the Rust client, its "torqued" row) and
# the C example `latency` (client/c/examples/latency.c: the same requests, count, warm-up,
# configurations cycled and percentiles), both with spin polling. One JSON line per measurement
# appended to OUT, then the medians over rounds and their ratio C / Rust on stderr.
#
#   bench/c_latency.sh ROUNDS OUT CBUILD [BINDIR [MODEL [MODE [N]]]]
#     CBUILD: the CMake build folder of client/c (holds `latency`);
#     BINDIR: torqued and torquectl, default target/release; MODEL panda; MODE spin; N 100000
set -euo pipefail
rounds=$1
out=$2
cbuild=$3
bin=${4:-target/release}
model=${5:-panda}
mode=${6:-spin}
n=${7:-100000}
instance=bench_c_$$
[ -s "$out" ] || echo "{\"date\": \"$(date -u +%F)\", \"commit\": \"$(git rev-parse --short HEAD)\", \"machine\": \"$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')\", \"cores\": $(nproc)}" > "$out"
"$bin/torqued" --instance "$instance" serve --model "$model" --mode "$mode" --workers 2 \
  > /dev/null 2>&1 &
server=$!
trap 'kill -TERM $server 2>/dev/null || true' EXIT
"$bin/torquectl" --instance "$instance" wait --seconds 30 > /dev/null
for round in $(seq 1 "$rounds"); do
  rust=$("$bin/torquectl" --instance "$instance" bench latency --model "$model" --n "$n" \
    --no-uds --json | python3 -c 'import json, sys; print(json.dumps(json.load(sys.stdin)["torqued"] | {"histogram": None}))')
  echo "{\"round\": $round, \"client\": \"rust\", \"server_mode\": \"$mode\", \"latency\": $rust}" >> "$out"
  c=$("$cbuild/latency" "$model" "$n" "$instance" spin rnea)
  echo "{\"round\": $round, \"client\": \"c\", \"server_mode\": \"$mode\", \"latency\": $c}" >> "$out"
done
python3 - "$out" "$mode" <<'EOF' >&2
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if '"client"' in l]
rows = [r for r in rows if r["server_mode"] == sys.argv[2]]
for key in ("p50_us", "p99_us", "mean_us"):
    med = {c: statistics.median(r["latency"][key] for r in rows if r["client"] == c) for c in ("rust", "c")}
    print(f"{key}: rust {med['rust']:.2f}, c {med['c']:.2f}, c / rust {med['c'] / med['rust']:.3f}"
          f" (medians of {sum(r['client'] == 'c' for r in rows)} rounds)")
EOF
