#!/usr/bin/env bash
# Installs everything the tests need on a fresh machine: the package with its
# test extras, the pinned npm players (package-lock.json), Debian's chromium.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check -e '.[test]'
if [ ! -d node_modules/x3dom ] || [ ! -d node_modules/x_ite ] || [ ! -d node_modules/three ] \
   || [ ! -d node_modules/gltf-validator ]; then
  npm ci --no-audit --no-fund --loglevel=error
fi
if ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    echo "install Debian's chromium (apt-get install chromium) for the browser tests" >&2
    exit 1
  fi
fi
