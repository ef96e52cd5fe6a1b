#!/usr/bin/env bash
# Installs surfmend's Debian 12 build, test and run dependencies (idempotent; needs root or sudo).
set -euo pipefail
PKGS=(cmake ninja-build g++ pkg-config
      libglfw3-dev libimgui-dev libstb-dev libepoxy-dev libglm-dev
      libopenmesh-dev catch2 libtbb-dev libcli11-dev nlohmann-json3-dev
      libcgal-dev libgmp-dev libmpfr-dev libboost-dev zlib1g-dev
      xvfb xauth x11-utils libgl1-mesa-dri imagemagick
      python3 python3-numpy python3-scipy admesh tetgen)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "deps: installing ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends \
      -o DPkg::Lock::Timeout=600 "${missing[@]}"
fi
