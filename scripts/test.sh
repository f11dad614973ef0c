#!/usr/bin/env bash
# The test command (README): the whole Rust suite in the `ci` profile (one
# build serves every test), the Python package (its wheel, pytest and the
# example notebook: scripts/test-python.sh), then the end-to-end checks that
# need outside programs (a one-machine Slurm cluster, headless Chromium).
# Under CI those prerequisites must be present; elsewhere a missing one is
# skipped with a note.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --profile ci --workspace
# A per-run metric added as one entry of the run record reaches the store,
# the exports and the tidy table of Python's DataFrame (roost-store's
# feature test-metric adds the entry; a build of its own).
cargo test --profile ci -p roost-sweep --features test-metric,parquet --test record_metric
# Every subset of the fast paths gives the plain stepping's bits, and each
# path is taken (roost-core's feature counters; docs/FASTPATHS.md).
cargo test --profile ci -p roost-core --features counters --test fastpaths
scripts/test-python.sh
for e2e in scripts/e2e-*.sh; do
  [ -e "$e2e" ] || continue
  echo "== $e2e"
  "$e2e"
done
