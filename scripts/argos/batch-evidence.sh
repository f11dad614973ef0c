#!/usr/bin/env bash
# Runs the evidence conditions of tests/data/argos/ (informed robots with 3
# and 4 sites; arena I at N = 50 and N = 100) in rounds, so that partial data
# covers every condition early; rerun to resume (the harness skips seeds
# already in a file). Needs ARGOS_PREFIX, ARGOS_CONTROLLER, ARGOS_LOOP and
# ARGOS_TEMPLATE (see README.md); OUT, JOBS and ROUNDS as in batch.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${OUT:-tests/data/argos}
jobs=${JOBS:-2}
run() { # name robots sites informed runs
  echo "$(date -u +%FT%TZ) round $round: $1 to $5 runs" >&2
  nice -n 19 python3 scripts/argos/harness.py --argos "$ARGOS_PREFIX" \
    --controller "$ARGOS_CONTROLLER" --loop "$ARGOS_LOOP" --template "$ARGOS_TEMPLATE" \
    --robots "$2" --sites "$3" --informed "$4" --runs "$5" --jobs "$jobs" --out "$out/$1.jsonl" ||
    echo "$(date -u +%FT%TZ) $1: the harness failed; rerun to resume" >&2
}
for round in ${ROUNDS:-1 2 3 4}; do
  run sites3-N20-rho0.3 20 3 0.3 $((round * 10))
  run sites4-N20-rho0.3 20 4 0.3 $((round * 10))
  run I-N50-rho0 50 2 0 $((20 + round * 5))
  run I-N100-rho0 100 2 0 $((round * 5))
done
echo "$(date -u +%FT%TZ) done" >&2
