#!/usr/bin/env bash
# Installs the system packages the test suite needs (Debian, as root).
# Idempotent; does nothing for packages already present.
set -euo pipefail
need=()
# Slurm (one-machine cluster for the sweep round trip), Chromium (viewer e2e).
{ command -v slurmctld || [ -x /usr/sbin/slurmctld ]; } >/dev/null || need+=(slurmctld slurmd slurm-client munge)
command -v chromium >/dev/null || need+=(chromium)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "ci-install: not root; skipping ${need[*]}" >&2
    exit 0
  fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
