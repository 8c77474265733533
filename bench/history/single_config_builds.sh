#!/usr/bin/env bash
# One configuration at a time (M and forward dynamics), two builds of torqued against each
# other and Pinocchio's C++ CRBA/ABA, in alternating rounds. One JSON line per measurement.
#
#   bench/history/single_config_builds.sh ROUNDS BEFORE_BINDIR AFTER_BINDIR [MODEL_URDF]
#
# Needs bench/pinocchio_bench/pinocchio_bench (bench/pinocchio_bench/build.sh VENV).
set -euo pipefail
rounds=$1
before=$2
after=$3
urdf=${4:-server/dynamics/models/panda_arm.urdf}
for round in $(seq 1 "$rounds"); do
  echo "{\"round\": $round, \"pinocchio\": $(bench/pinocchio_bench/pinocchio_bench "$urdf" 1)}"
  for build in before after; do
    bin=$before
    [ "$build" = after ] && bin=$after
    for op in mass-matrix forward; do
      echo "{\"round\": $round, \"build\": \"$build\", \"torqued\": $("$bin/torqued" bench --model "$urdf" --op "$op" --batch 1 --threads 1 --seconds 1 --json)}"
    done
  done
done
