#!/usr/bin/env bash
# Set up and run the whole default test suite (what CI runs):
#   1. the core and bpy-module suites on Blender 4.5 LTS and 5.3 (bpy as a module, one venv each);
#   2. the real-Blender scenario: the built zip in Debian's Blender 4.3 with a window under Xvfb
#      (tests/real_blender; needs root; its Debian root is cached in EA_CACHE, /var/cache/emotional-avatar).
#   bash scripts/test.sh [pytest options]        (EA_REAL_BLENDER=0 leaves step 2 out, saying so)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
start=$(date +%s)
fresh=$([ -d .venv/blender45 ] && echo false || echo true)     # a first run also makes the venvs
bash scripts/setup.sh blender45 blender53
echo "== building the extension (linux-x64)"
.venv/blender45/bin/python scripts/build_extension.py --platform linux-x64
echo "== test oracle (tests/oracle: npm ci when node_modules is absent or the lock changed)"
bash tests/oracle/install.sh || echo "== oracle set-up failed: tests/core/test_expression_net_oracle.py will fail"
setup_s=$(( $(date +%s) - start ))
echo "== set-up took $setup_s s"
declare -A took=()

status=0
for env in blender45 blender53; do
  echo "== tests on $env ($(.venv/$env/bin/python -c 'import bpy; print("Blender", bpy.app.version_string)'))"
  t0=$(date +%s)
  .venv/$env/bin/python -m pytest tests --ignore=tests/real_blender "$@" || status=$?
  took[$env]=$(( $(date +%s) - t0 ))
  echo "== $env suite took ${took[$env]} s"
done

if [ "${EA_REAL_BLENDER:-1}" = 0 ]; then
  echo "== real-Blender scenario LEFT OUT (EA_REAL_BLENDER=0): the zip was not tried in a real Blender"
else
  echo "== real-Blender scenario (Debian Blender 4.3 under Xvfb, the built zip, its own wheels only)"
  t0=$(date +%s)
  .venv/blender45/bin/python -m pytest tests/real_blender "$@" || status=$?
  took[real_blender]=$(( $(date +%s) - t0 ))
  echo "== real-Blender scenario took ${took[real_blender]} s (screenshots: build/real_blender)"
fi
# the durations of this run, for bench/suite_durations.py (docs/testing.md quotes the last run's, not hand-typed ones)
mkdir -p build
printf '{"date_utc": "%s", "commit": "%s", "fresh_venvs": %s, "exit_status": %d, "cpus": %d, "setup_s": %d, "blender45_s": %s, "blender53_s": %s, "real_blender_s": %s, "total_s": %d}\n' \
  "$(date -u '+%Y-%m-%d %H:%M UTC')" "$(git rev-parse --short=10 HEAD 2>/dev/null || echo unknown)" "$fresh" "$status" \
  "$(nproc)" "$setup_s" "${took[blender45]:-null}" "${took[blender53]:-null}" "${took[real_blender]:-null}" \
  "$(( $(date +%s) - start ))" > build/test_run.json
exit $status
