#!/usr/bin/env bash
# Runs the flocking reference conditions (N = 10 and 50, 200 runs each) into
# tests/data/argos/; rerun to resume. Needs ARGOS_PREFIX and FLOCKING_DIR,
# the folder holding libfootbot_flocking.so, libflocking_log.so and
# experiments/flocking.argos (README.md); JOBS as in batch.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${OUT:-tests/data/argos}
for n in 10 50; do
  python3 scripts/argos/flocking.py --argos "$ARGOS_PREFIX" \
    --controller "$FLOCKING_DIR/libfootbot_flocking.so" --loop "$FLOCKING_DIR/libflocking_log.so" \
    --template "$FLOCKING_DIR/experiments/flocking.argos" --robots "$n" --runs "${RUNS:-200}" \
    --jobs "${JOBS:-2}" --out "$out/flocking-N$n.jsonl"
done
