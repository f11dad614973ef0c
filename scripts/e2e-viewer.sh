#!/usr/bin/env bash
# End-to-end check of `roost view` in headless Debian chromium via Playwright
# (tests/e2e/viewer.mjs). Under CI (CI=true) a missing chromium or node is an
# error; elsewhere the check is skipped with a note. Writes
# target/e2e/viewer.png (the CI artefact).
set -euo pipefail
cd "$(dirname "$0")/.."
chromium_bin="${CHROMIUM:-/usr/bin/chromium}"
for tool in "$chromium_bin" node npm; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    if [ "${CI:-}" = "true" ]; then
      echo "e2e-viewer: $tool not found (scripts/ci-install.sh installs chromium)" >&2
      exit 1
    fi
    echo "e2e-viewer: skipped: $tool not found (apt-get install chromium to run it)"
    exit 0
  fi
done
if [ ! -x target/ci/roost ]; then
  cargo build --profile ci -p roost
fi
(
  cd tests/e2e
  if [ -f package-lock.json ]; then
    npm ci --no-audit --no-fund --loglevel=error
  else
    npm install --no-audit --no-fund --loglevel=error
  fi
)
CHROMIUM="$chromium_bin" node tests/e2e/viewer.mjs
