#!/usr/bin/env bash
# Builds pinocchio_bench against the Pinocchio of a Python environment (`pip install pin`),
# with the instruction set the pip wheel was built for (x86-64 baseline; -march=native would
# change Eigen's alignment and break the ABI with the wheel's libraries):
#   bench/pinocchio_bench/build.sh /path/to/venv   (needs g++ and Eigen 3 headers)
set -euo pipefail
venv=$1
prefix=$(echo "$venv"/lib/python3*/site-packages/cmeel.prefix)
here=$(dirname "$0")
g++ -O3 -DNDEBUG -std=c++17 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_TYPEDEF_SHARED_PTR "$here/pinocchio_bench.cpp" -o "$here/pinocchio_bench" \
  -I"$prefix/include" -I/usr/include/eigen3 -I/usr/include/urdfdom_headers -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" \
  -lpinocchio_default -lpinocchio_parsers -lboost_filesystem -lurdfdom_model
