#!/usr/bin/env bash
# Installs the Debian 12 packages pcl_mchmm needs, only when some are missing (apt-get needs root).
set -euo pipefail
PACKAGES=(build-essential cmake pkg-config libpcl-dev libeigen3-dev libboost-dev libboost-program-options-dev libgtest-dev
          libbenchmark-dev nlohmann-json3-dev libtinyobjloader-dev
          ccache gnuplot-nox libxml2-utils xvfb xauth doxygen libopen3d-dev)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "[pcl_mchmm] installing: ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
