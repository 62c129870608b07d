#!/usr/bin/env bash
# Installs every build and test dependency of lmm from Debian bookworm's
# repositories. Idempotent: packages already present are left alone, and
# apt's lists are refreshed only when something is missing.
set -euo pipefail
PKGS=(
  build-essential cmake ninja-build pkg-config git
  libembree-dev libtbb-dev libglm-dev catch2
  nlohmann-json3-dev libcli11-dev libfmt-dev
  libstb-dev libtinyobjloader-dev libtinyexr-dev
  # glTF 2.0 and other model files (core/mesh_assimp.cpp); Assimp's test
  # models are the corpus of tests/test_gltf.cpp (/usr/share/assimp/models)
  libassimp-dev assimp-testmodels
  # GL shadow-map module: headless EGL (Mesa llvmpipe when there is no GPU)
  libepoxy-dev libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
  # Vulkan shadow-volume module (lavapipe when there is no GPU), CGAL silhouettes
  libvulkan-dev mesa-vulkan-drivers glslang-tools vulkan-validationlayers
  libcgal-dev libgmp-dev libmpfr-dev
  # lmm bench plots; clang + its runtime for the libFuzzer targets
  gnuplot-nox clang-14 libclang-rt-14-dev
  # mpirun -np N lmm render (docs/mpi.md); lmm builds and runs alone without them
  libopenmpi-dev openmpi-bin
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all ${#PKGS[@]} packages present"
fi
