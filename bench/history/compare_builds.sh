#!/usr/bin/env bash
# Alternating-round comparison of torqued builds on this machine: kernel (in process), single
# request latency and batch throughput through a spin-mode server, each build's server queried
# by its own torquectl. Prints one JSON line per measurement; medians are taken afterwards.
#
#   bench/history/compare_builds.sh ROUNDS NAME=BINDIR [NAME=BINDIR ...]
#
# BINDIR holds `torqued` and `torquectl` of one build (e.g. target/release).
set -euo pipefail
rounds=$1; shift
for round in $(seq 1 "$rounds"); do
  for build in "$@"; do
    name=${build%%=*}; dir=${build#*=}
    k1=$("$dir/torqued" bench --model panda --batch 4096 --kernel simd --threads 1 --json --seconds 1)
    k0=$("$dir/torqued" bench --model panda --batch 1 --kernel scalar --json --seconds 1)
    instance="cmp_${name}_$$_$round"
    "$dir/torqued" --instance "$instance" serve --model panda --mode spin --workers 2 >/dev/null 2>&1 &
    server=$!
    for _ in $(seq 100); do "$dir/torquectl" --instance "$instance" models >/dev/null 2>&1 && break; sleep 0.1; done
    lat=$("$dir/torquectl" --instance "$instance" bench latency --model panda --n 20000 --no-uds --json)
    thr=$("$dir/torquectl" --instance "$instance" bench throughput --model panda --batch 4096 --in-flight 2 --seconds 1 --json)
    kill -TERM "$server"; wait "$server" || true
    python3 - "$name" "$round" "$k1" "$k0" "$lat" "$thr" <<'PY'
import json, sys
name, rnd, k1, k0, lat, thr = sys.argv[1:]
k1, k0, lat, thr = (json.loads(x) for x in (k1, k0, lat, thr))
print(json.dumps({
    "build": name, "round": int(rnd),
    "batch4096_ns_per_config": k1["ns_per_config"],
    "single_scalar_ns": k0["ns_per_config"],
    "latency_p50_us": lat["torqued"]["p50_us"], "echo_p50_us": lat["echo"]["p50_us"],
    "latency_p99_us": lat["torqued"]["p99_us"],
    "throughput_configs_per_s": thr["configs_per_s"],
    "throughput_fraction_of_in_process": thr.get("fraction_of_in_process"),
}))
PY
  done
done
