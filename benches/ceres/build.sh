#!/bin/sh
# Builds finger_ceres against Debian's Ceres (libceres-dev, which brings Eigen and glog).
set -eu
cd "$(dirname "$0")"
if ! [ -f /usr/include/ceres/ceres.h ]; then
  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y libceres-dev g++
fi
FLAGS="-O3 -march=native -DNDEBUG -std=c++17"
# The flags are compiled in so that the JSON output records them.
g++ $FLAGS -DCXXFLAGS_STR="\"$FLAGS\"" -I/usr/include/eigen3 finger_ceres.cc -o finger_ceres \
  -lceres -lglog -lgflags -lpthread
echo "built $(pwd)/finger_ceres"
