#!/usr/bin/env bash
# Same-run comparison of torqued's engine with Pinocchio's C++ algorithms on one core, in
# alternating rounds (the median is taken afterwards). Prints one JSON line per measurement.
#
#   bench/history/full_dynamics_bench.sh ROUNDS [MODEL_URDF] [BINDIR]
#
# Needs bench/pinocchio_bench/pinocchio_bench (bench/pinocchio_bench/build.sh VENV, after
# `pip install pin` in VENV). MODEL_URDF defaults to the built-in Panda's file.
set -euo pipefail
rounds=$1
urdf=${2:-server/dynamics/models/panda_arm.urdf}
bin=${3:-target/release}
for round in $(seq 1 "$rounds"); do
  echo "{\"round\": $round, \"pinocchio\": $(bench/pinocchio_bench/pinocchio_bench "$urdf" 1)}"
  for op in rnea gravity mass-matrix nle forward; do
    for batch in 1 4096; do
      echo "{\"round\": $round, \"torqued\": $("$bin/torqued" bench --model "$urdf" --op "$op" --batch "$batch" --threads 1 --seconds 1 --json)}"
    done
  done
done
