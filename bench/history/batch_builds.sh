#!/usr/bin/env bash
# Batched M and forward dynamics of builds of torqued against the same round's Pinocchio, on
# one and on two threads, in alternating rounds. Prints one JSON line per measurement.
#
#   bench/history/batch_builds.sh ROUNDS BINDIR... [-- MODEL_URDF]
#
# Each BINDIR holds a `torqued` binary. Per round: Pinocchio's C++ algorithms
# (bench/pinocchio_bench/pinocchio_bench, built by bench/pinocchio_bench/build.sh VENV after
# `pip install pin`), then for every build `torqued bench --op mass-matrix|forward --batch 4096
# --threads 1|2 --seconds 1`; the builds' order is reversed in every other round, so that no
# build always runs right after another.
set -euo pipefail
rounds=$1
shift
bindirs=()
urdf=server/dynamics/models/panda_arm.urdf
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then
    urdf=$2
    break
  fi
  bindirs+=("$1")
  shift
done
for round in $(seq 1 "$rounds"); do
  echo "{\"round\": $round, \"pinocchio\": $(bench/pinocchio_bench/pinocchio_bench "$urdf" 0.5)}"
  order=("${bindirs[@]}")
  if [ $((round % 2)) -eq 0 ]; then
    order=()
    for ((i = ${#bindirs[@]} - 1; i >= 0; i--)); do order+=("${bindirs[$i]}"); done
  fi
  for op in mass-matrix forward; do
    for threads in 1 2; do
      for bindir in "${order[@]}"; do
        echo "{\"round\": $round, \"build\": \"$bindir\", \"torqued\": $("$bindir/torqued" bench --model "$urdf" --op "$op" --batch 4096 --threads "$threads" --seconds 1 --json)}"
      done
    done
  done
done
