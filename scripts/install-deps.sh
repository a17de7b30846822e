#!/usr/bin/env bash
# Installs the Debian 12 packages shapestudy needs (as root, or through sudo for a user who has
# it). Does nothing when all are there.
#   bash scripts/install-deps.sh [--with-paraview] [--with-fuzz] [--with-liggghts]
# --with-paraview: also ParaView (paraview, python3-paraview) and a virtual display (xvfb) for its
#   test, which opens and renders the frames (about 80 MB more); without them that test reads the
#   XDMF against its structure only.
# --with-fuzz: clang and libFuzzer for scripts/fuzz.sh.
# --with-liggghts: LIGGGHTS-PUBLIC 3.8 for bench/liggghts_compare.py (the same scene in both codes).
set -euo pipefail
PKGS=(cmake g++ ninja-build ccache git
  libcgal-dev libeigen3-dev libccd-dev libfcl-dev libopenvdb-dev libboost-iostreams-dev
  libhdf5-dev libopenmpi-dev openmpi-bin libtbb-dev libcli11-dev libtomlplusplus-dev
  libgtest-dev libbenchmark-dev
  python3-numpy python3-matplotlib python3-h5py hdf5-tools)
for a in "$@"; do
  case "$a" in
    --with-paraview) PKGS+=(paraview python3-paraview xvfb xauth) ;;
    --with-fuzz) PKGS+=(clang-14 libclang-rt-14-dev libomp-14-dev) ;;
    --with-liggghts) PKGS+=(liggghts) ;;
    *) echo "install-deps: unknown option $a (--with-paraview, --with-fuzz, --with-liggghts)" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
# As root: apt-get directly (a root Debian machine often has no sudo); otherwise through sudo.
as_root=()
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    as_root=(sudo)
  else
    echo "install-deps: installing packages needs root: run this as root, or install sudo" >&2
    exit 1
  fi
fi
"${as_root[@]}" apt-get update -q
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
