#!/usr/bin/env bash
# Set up everything ehgrn needs from a bare machine: Debian's OSMesa (offscreen rendering) and
# Node.js (the independent MCAP reader of the tests), a virtual environment in .venv, and the
# package with its test extras. Safe to run again: what is there already is kept.
set -euo pipefail
cd "$(dirname "$0")/.."

missing=()
dpkg -s libosmesa6 >/dev/null 2>&1 || missing+=(libosmesa6)
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)
command -v ip >/dev/null 2>&1 || missing+=(iproute2)  # the two-node Ray test's network namespace
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
  else
    echo "setup: please install ${missing[*]} (Debian packages) first" >&2
    exit 1
  fi
fi

[ -x .venv/bin/python ] || python3 -m venv .venv
log=$(mktemp)
if ! { .venv/bin/python -m pip install -q --upgrade pip && .venv/bin/python -m pip install -q -e ".[test,plot]"; } >"$log" 2>&1; then
  cat "$log" >&2
  exit 1
fi
rm -f "$log"
.venv/bin/python -c "import ehgrn, mujoco, geomdl, cma, mcap, sklearn" 
# Compile the loop's numba kernels into their cache once (about 80 s of CPU on a fresh
# install; afterwards a run loads them in under a second): two short runs that reach them all.
for scene in fig4_two_targets_moving_obstacle epuck_single_target; do
  .venv/bin/ehgrn run "scenes/$scene.toml" --set duration=2 >/dev/null
done
