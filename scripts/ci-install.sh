#!/usr/bin/env bash
# Installs what the test suite needs (as root): Debian packages, and the
# Python packages from PyPI that build and test the Python package
# (scripts/test-python.sh). Idempotent; does nothing for packages already
# present.
set -euo pipefail
need=()
# Slurm (one-machine cluster for the sweep round trip), Chromium (viewer e2e),
# valgrind (the instruction-count budget, scripts/check-instructions.py).
{ command -v slurmctld || [ -x /usr/sbin/slurmctld ]; } >/dev/null || need+=(slurmctld slurmd slurm-client munge)
command -v chromium >/dev/null || need+=(chromium)
command -v valgrind >/dev/null || need+=(valgrind)
# Python 3 with pip, for the Python package (Debian's python3 comes without).
python3 -m pip --version >/dev/null 2>&1 || need+=(python3-pip)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "ci-install: not root; skipping ${need[*]}" >&2
    exit 0
  fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

# Python: maturin builds the wheel; pytest, pandas, tqdm and matplotlib for
# its tests, mypy for the stub check; nbclient, nbformat and ipykernel
# execute the example notebook.
py_need=()
for m in maturin:maturin pytest:pytest numpy:numpy pandas:pandas tqdm:tqdm \
         matplotlib:matplotlib nbclient:nbclient nbformat:nbformat ipykernel:ipykernel \
         mypy:mypy; do
  mod=${m%%:*} pkg=${m#*:}
  python3 -c "import $mod" 2>/dev/null || py_need+=("$pkg")
done
if [ ${#py_need[@]} -gt 0 ]; then
  if ! command -v python3 >/dev/null; then
    echo "ci-install: no python3; skipping ${py_need[*]}" >&2
  elif [ "$(id -u)" -ne 0 ]; then
    echo "ci-install: not root; skipping ${py_need[*]}" >&2
  else
    # A fresh Debian python3 is "externally managed" (PEP 668) and refuses
    # pip outright; this is a throw-away CI machine, so install beside apt's.
    # (Other Pythons, pyenv's or a venv, ignore the variable.)
    PIP_BREAK_SYSTEM_PACKAGES=1 python3 -m pip install --quiet --disable-pip-version-check \
      --root-user-action=ignore "${py_need[@]}"
  fi
fi
