#!/usr/bin/env bash
# Zenoh (TCP on loopback) against iceoryx2, same run: three servers of Panda on their own
# instances and ports (`torqued serve --model panda --workers W --zenoh-listen
# tcp/127.0.0.1:PORT`), then ROUNDS rounds of the example `zenoh_vs_iceoryx2` (client/lib/examples)
# against the first server's instance over iceoryx2 and over Zenoh with one, two and three of
# the servers: one configuration's round trip (p50/p99) and the throughput of batches of 4096.
# One JSON line per measurement appended to OUT; medians on stderr.
#
#   bench/zenoh.sh ROUNDS OUT [BINDIR [WORKERS]]
#     BINDIR: torqued and the example's binary (examples/zenoh_vs_iceoryx2), default target/ci;
#     WORKERS per server, default 1
set -euo pipefail
rounds=$1
out=$2
bin=${3:-target/ci}
workers=${4:-1}
example="$bin/examples/zenoh_vs_iceoryx2"
[ -x "$example" ] || { echo "$example is missing: cargo build --profile ci -p torqued-client --features zenoh --example zenoh_vs_iceoryx2" >&2; exit 1; }
[ -s "$out" ] || echo "{\"date\": \"$(date -u +%F)\", \"commit\": \"$(git rev-parse --short HEAD)\", \"machine\": \"$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')\", \"cores\": $(nproc), \"workers_per_server\": $workers}" > "$out"
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
# The servers do not meet each other (no gossip, no multicast): a client given one endpoint uses
# one server.
config=$(mktemp --suffix .json5)
echo '{ mode: "peer", scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }' > "$config"
servers=()
endpoints=()
trap 'kill -TERM "${servers[@]}" 2>/dev/null || true' EXIT
for k in 1 2 3; do
  port=$(free_port)
  "$bin/torqued" --instance "bench_zenoh_$$_$k" serve --model panda --workers "$workers" \
    --zenoh-listen "tcp/127.0.0.1:$port" --zenoh-config "$config" > /dev/null 2>&1 &
  servers+=($!)
  endpoints+=("tcp/127.0.0.1:$port")
done
for round in $(seq 1 "$rounds"); do
  for used in 1 2 3; do
    zenoh_args=()
    for e in "${endpoints[@]:0:$used}"; do zenoh_args+=(--zenoh "$e"); done
    "$example" --instance "bench_zenoh_$$_1" "${zenoh_args[@]}" --rounds 1 --n 3000 --seconds 2 |
      sed "s/{\"round\": 1/{\"round\": $round/" >> "$out"
  done
done
python3 - "$out" <<'PY' >&2
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if '"zenoh_servers"' in l]
for n in sorted({r["zenoh_servers"] for r in rows}):
    sel = [r for r in rows if r["zenoh_servers"] == n]
    med = lambda k: statistics.median(r[k] for r in sel)
    print(f"{n} server(s), {len(sel)} rounds: round trip p50 iceoryx2 {med('iceoryx2_p50_us'):.1f} us,"
          f" zenoh {med('zenoh_p50_us'):.1f} us (p99 {med('iceoryx2_p99_us'):.1f} / {med('zenoh_p99_us'):.1f});"
          f" batches of 4096: iceoryx2 {med('iceoryx2_configs_per_s'):.0f}/s, zenoh {med('zenoh_configs_per_s'):.0f}/s"
          f" ({med('zenoh_configs_per_s') / med('iceoryx2_configs_per_s'):.2f} of iceoryx2);"
          f" bare Zenoh queryable, same bytes: {med('floor_single_p50_us'):.1f} us one, {med('floor_batch_p50_us'):.0f} us a batch")
PY
