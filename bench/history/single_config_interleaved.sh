#!/usr/bin/env bash
# One configuration at a time (M and forward dynamics), Pinocchio's C++ CRBA/ABA and one or
# more builds of torqued in short interleaved rounds (0.2 s per measurement), so that every
# round's figures come from the same second of a noisy machine and the ratio per round means
# something. One JSON line per measurement; take the medians of the per-round ratios.
#
#   bench/history/single_config_interleaved.sh ROUNDS BINDIR... [-- MODEL_URDF]
#
# Needs bench/pinocchio_bench/pinocchio_bench (bench/pinocchio_bench/build.sh VENV).
set -euo pipefail
rounds=$1
shift
bins=()
urdf=server/dynamics/models/panda_arm.urdf
while [ $# -gt 0 ]; do
  if [ "$1" = -- ]; then urdf=$2; break; fi
  bins+=("$1")
  shift
done
for round in $(seq 1 "$rounds"); do
  echo "{\"round\": $round, \"pinocchio\": $(bench/pinocchio_bench/pinocchio_bench "$urdf" 0.2)}"
  for bin in "${bins[@]}"; do
    for op in mass-matrix forward; do
      echo "{\"round\": $round, \"build\": \"$bin\", \"torqued\": $("$bin/torqued" bench --model "$urdf" --op "$op" --batch 1 --threads 1 --seconds 0.2 --json)}"
    done
  done
done
