#!/usr/bin/env bash
# torqued's engine against Pinocchio's C++ algorithms, one core, in the same run: for every
# model, ROUNDS alternating rounds of Pinocchio (bench/pinocchio_bench) and `torqued bench`
# (one configuration and a batch of 4096, one thread) for RNEA, gravity, M, nonlinear effects
# and forward dynamics (Pinocchio's ABA). One JSON line per measurement, into OUT; then
# `bench/tables.py OUT` prints the results page's tables from those lines. With several
# BINDIRs (builds of different commits), every round runs each of them in turn, and the
# tables compare them too.
#
#   bench/run.sh ROUNDS OUT [BINDIR ...]
#
# Needs: a release build (`cargo build --release`, BINDIR defaults to target/release), and
# PINOCCHIO_VENV, a virtual environment with `pip install pin example-robot-data`, for which
# bench/pinocchio_bench/build.sh builds the C++ benchmark (g++, Eigen 3 and urdfdom headers:
# `apt install libeigen3-dev liburdfdom-headers-dev`). Models: the built-in Panda, UR5 and
# Solo-12 files, and Talos (44 dof, example-robot-data's talos_full_v2.urdf, mimic joints as
# independent dofs as Pinocchio takes them); Solo-12 and Talos also with a free-flyer root
# joint, with one frame Jacobian (of the first link listed) and the placements of the feet
# (torqued: frames of all the links listed).
set -euo pipefail
rounds=$1
out=$2
shift 2
bins=("${@:-target/release}")
venv=${PINOCCHIO_VENV:?set PINOCCHIO_VENV to a venv with pin and example-robot-data}
pinocchio=bench/pinocchio_bench/pinocchio_bench
[ -x "$pinocchio" ] || bench/pinocchio_bench/build.sh "$venv"
robots=$(echo "$venv"/lib/python3*/site-packages/cmeel.prefix/share/example-robot-data/robots)
# name, URDF, root joint, links for kinematics (- for none)
models=(
  "panda server/dynamics/models/panda_arm.urdf fixed -"
  "ur5 server/dynamics/models/ur5.urdf fixed -"
  "solo12 server/dynamics/models/solo12_fixed.urdf fixed -"
  "talos $robots/talos_data/robots/talos_full_v2.urdf fixed -"
  "solo12-floating server/dynamics/models/solo12_fixed.urdf free-flyer FL_FOOT,FR_FOOT,HL_FOOT,HR_FOOT"
  "talos-floating $robots/talos_data/robots/talos_full_v2.urdf free-flyer left_sole_link,right_sole_link,gripper_left_base_link,gripper_right_base_link"
)
machine=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
isa=$(grep -m1 -o -w -E "avx512f" /proc/cpuinfo || grep -m1 -o -w "avx2" /proc/cpuinfo || echo none)
commit=$(git rev-parse --short HEAD)$(git diff --quiet HEAD -- server || echo "+changes")
echo "{\"date\": \"$(date -u +%F)\", \"commit\": \"$commit\", \"machine\": \"$machine\", \"widest\": \"$isa\", \"cores\": $(nproc)}" > "$out"
for round in $(seq 1 "$rounds"); do
  for entry in "${models[@]}"; do
    read -r name urdf root links <<< "$entry"
    # BENCH_MODELS="panda talos" runs those only.
    [[ -z "${BENCH_MODELS:-}" || " $BENCH_MODELS " == *" $name "* ]] || continue
    pinocchio_args=("$urdf" 1 "$root")
    [ "$links" = - ] || pinocchio_args+=("$links")
    echo "{\"round\": $round, \"name\": \"$name\", \"pinocchio\": $("$pinocchio" "${pinocchio_args[@]}")}" >> "$out"
    ops=(rnea gravity mass-matrix nle forward)
    [ "$links" = - ] || ops+=(jacobian frames)
    for bin in "${bins[@]}"; do
      for op in "${ops[@]}"; do
        for batch in 1 4096; do
          # (Fixed models without links take the flags every build has.)
          extra=()
          [ "$root" = fixed ] || extra+=(--root-joint "$root")
          [ "$links" = - ] || extra+=(--links "$links" --link "${links%%,*}")
          line=$("$bin/torqued" bench --model "$urdf" --mimic-independent "${extra[@]}" \
            --op "$op" --batch "$batch" --threads 1 --seconds 1 --json)
          echo "{\"round\": $round, \"name\": \"$name\", \"build\": \"$bin\", \"torqued\": $line}" >> "$out"
        done
      done
    done
  done
done
echo "wrote $out; tables: bench/tables.py $out" >&2
