#!/usr/bin/env bash
# Installs what cornfusion needs and is missing: the Debian packages of scripts/deps.txt and the
# npm packages the interop tests use (locked by test/interop/npm/package-lock.json).
# Usage: scripts/setup.sh [BUILD_DIR]   (idempotent; fast when everything is present)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build_dir=${1:-build}
case "$build_dir" in /*) ;; *) build_dir="$root/$build_dir" ;; esac

missing=()
while read -r pkg cmd _; do
  [[ -z "${pkg:-}" || "$pkg" == \#* ]] && continue
  if [[ -n "${cmd:-}" && "$cmd" != \#* ]] && command -v "$cmd" >/dev/null 2>&1; then continue; fi
  if dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then continue; fi
  missing+=("$pkg")
done < "$here/deps.txt"

if ((${#missing[@]})); then
  echo "setup: installing ${#missing[@]} missing Debian package(s): ${missing[*]}"
  if [[ $(id -u) -ne 0 ]]; then
    echo "setup: error: not root; run as root or install them yourself: apt-get install ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm packages for the interop tests, installed into the build tree (never into the source tree), without
# running any package's install scripts (none is needed; protobufjs, under @mcap/support, has one).
npm_src="$root/test/interop/npm"
npm_dst="$build_dir/npm"
if [[ -f "$npm_src/package-lock.json" ]]; then
  mkdir -p "$npm_dst"
  if ! cmp -s "$npm_src/package-lock.json" "$npm_dst/package-lock.json" || [[ ! -d "$npm_dst/node_modules" ]]; then
    echo "setup: installing npm packages for the interop tests into $npm_dst"
    cp "$npm_src/package.json" "$npm_src/package-lock.json" "$npm_dst/"
    (cd "$npm_dst" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error)
  fi
fi
