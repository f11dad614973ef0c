#!/usr/bin/env bash
# The Python package (python/): builds and installs the wheel with the
# README's install line (`pip install ./python`, through maturin), then runs
# its tests (`pytest python/tests`, which compare it with the `roost` binary
# of `cargo test --profile ci`), the tests of the ARGoS comparison scripts
# (`pytest scripts/argos`), and executes the example notebook
# (examples/notebook.ipynb) with nbclient; any cell error fails.
#
# The wheel is built in the `ci` profile (MATURIN_PEP517_ARGS, unless set),
# in the workspace's target folder, so that it reuses what `cargo test
# --profile ci` compiled instead of a second, LTO build of every crate; the
# README's line alone builds the `release` profile, the one to time.
#
# Under CI the prerequisites (python3 with pip; maturin, pytest, numpy,
# pandas, tqdm, matplotlib, mypy, nbclient, nbformat, ipykernel from
# scripts/ci-install.sh) must be present; elsewhere a missing one is skipped
# with a note (pandas, tqdm, matplotlib and mypy only skip the tests that
# use them).
set -euo pipefail
cd "$(dirname "$0")/.."

skip() {
  if [ -n "${CI:-}" ]; then
    echo "test-python: $1 but CI is set (run scripts/ci-install.sh as root)" >&2
    exit 1
  fi
  echo "test-python: skipped ($1; scripts/ci-install.sh installs it)"
  exit 0
}

command -v python3 >/dev/null || skip "python3 is not installed"
python3 -m pip --version >/dev/null 2>&1 || skip "pip is not installed"
for mod in maturin pytest numpy nbclient nbformat ipykernel; do
  python3 -c "import $mod" 2>/dev/null || skip "the Python package $mod is not installed"
done
for mod in pandas tqdm matplotlib mypy; do
  if ! python3 -c "import $mod" 2>/dev/null; then
    [ -z "${CI:-}" ] || skip "the Python package $mod is not installed"
    echo "test-python: $mod is not installed; the tests that use it are skipped"
  fi
done
# pip refuses to install into an "externally managed" Python (PEP 668:
# Debian's python3 outside a virtual environment). On a CI machine install
# beside apt's packages, as scripts/ci-install.sh does; elsewhere leave the
# system alone.
if python3 -c 'import os, sys, sysconfig
managed = os.path.exists(os.path.join(sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED"))
sys.exit(0 if managed and sys.prefix == sys.base_prefix else 1)'; then
  [ -n "${CI:-}" ] || skip "python3 is externally managed (PEP 668); run this in a virtual environment"
  export PIP_BREAK_SYSTEM_PACKAGES=1
fi

target=${CARGO_TARGET_DIR:-target}
export MATURIN_PEP517_ARGS=${MATURIN_PEP517_ARGS:---profile ci --features test-hooks}
echo "== python: pip install ./python (maturin $MATURIN_PEP517_ARGS)"
start=$(date +%s)
# The installed maturin builds it (no isolated build environment to fetch).
python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore \
  --no-build-isolation --force-reinstall --no-deps ./python
echo "test-python: wheel built and installed in $(( $(date +%s) - start )) s"

# The tests compare with this checkout's binary (built by cargo test).
if [ -z "${ROOST_BIN:-}" ] && [ -x "$target/ci/roost" ]; then
  export ROOST_BIN=$target/ci/roost
fi
[ -n "${ROOST_BIN:-}" ] || cargo build --profile ci -p roost
export ROOST_BIN=${ROOST_BIN:-$target/ci/roost}

echo "== python: pytest python/tests"
# From the repository root the checkout's python/roost (without its
# compiled half) must not shadow the installed package: pytest runs with
# rootdir-relative imports of python/tests only.
python3 -m pytest -q -p no:cacheprovider python/tests

echo "== python: pytest scripts/argos (the ARGoS comparison scripts' arithmetic)"
python3 -m pytest -q -p no:cacheprovider scripts/argos

echo "== python: examples/notebook.ipynb"
python3 python/tests/run_notebook.py examples/notebook.ipynb
