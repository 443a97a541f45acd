#!/usr/bin/env bash
# Installs every build and test dependency of urcam from Debian 12 packages (needs root or sudo).
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev
  coinor-libipopt-dev
  libnlopt-cxx-dev
  libfcl-dev libccd-dev libqhull-dev
  liburdfdom-dev liburdfdom-headers-dev libconsole-bridge-dev
  libopencv-imgproc-dev libopencv-imgcodecs-dev
  libyaml-cpp-dev
  nlohmann-json3-dev
  libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liborocos-kdl-dev libkdl-parser-dev
  chromium libcpp-httplib-dev
)
# Node.js for the HTML report's JavaScript (tools/web): Debian's, unless a node with npm is there.
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

# tools/web/node_modules (three.js, esbuild, playwright-core) exactly as in package-lock.json; no
# browser download: the tests use Debian's chromium.
web_deps() {
  (cd "$(dirname "$0")/../tools/web" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit \
    --no-fund --loglevel=error)
}

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  web_deps
  exit 0
fi

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
web_deps
