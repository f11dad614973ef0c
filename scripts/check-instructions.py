#!/usr/bin/env python3
"""The performance regression check: instruction counts of the four
benchmark runs of docs/PERFORMANCE.md, and of a flocking run, against a
committed budget.

    scripts/check-instructions.py            # build, count, compare (CI)
    scripts/check-instructions.py --update   # write the counts as the new budget

It builds `crates/roost-core/examples/benchmark.rs` in the release profile,
runs each benchmark run once under callgrind (instructions, not wall time:
the same binary counts the same on any idle or busy machine of a kind) and
compares with scripts/bench/instructions.json. It fails, naming the run,
when a run costs more than 3 % over its budget, or when its outcome
differs (the budget was counted on other work: a model change, whose
CHANGELOG entry should come with `--update`). A run more than 3 % under
budget passes with a note to lower the budget.

Needs valgrind (scripts/ci-install.sh installs it). Under CI a missing one
is an error; elsewhere the check is skipped with a note.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
BUDGET = ROOT / "scripts" / "bench" / "instructions.json"
RUNS = [
    ("aggregated", "paper"),
    ("aggregated", "argos-2018"),
    ("walking", "paper"),
    ("walking", "argos-2018"),
    ("flocking", "paper"),
]
TOLERANCE = 0.03


def build() -> pathlib.Path:
    subprocess.run(
        ["cargo", "build", "--release", "-p", "roost-core", "--example", "benchmark"],
        cwd=ROOT,
        check=True,
    )
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "examples" / "benchmark"


def count(binary: pathlib.Path, run: str, profile: str) -> tuple[int, str]:
    """Instructions of one run under callgrind, and the run's outcome."""
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "callgrind.out"
        p = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(binary), run, profile],
            capture_output=True,
            text=True,
        )
        if p.returncode != 0:
            sys.exit(f"check-instructions: {run} {profile}: the run failed:\n{p.stderr}")
        summary = re.search(r"^summary: (\d+)$", out.read_text(), re.M)
        if summary is None:
            sys.exit(f"check-instructions: {run} {profile}: no instruction count in callgrind's output")
        return int(summary.group(1)), p.stdout.strip()


def commit() -> str:
    """The commit counted, marked "-dirty" when the tree has changes not yet
    committed (then the counts are of the commit that will hold them)."""
    p = subprocess.run(
        ["git", "describe", "--always", "--dirty", "--abbrev=7", "--exclude", "*"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    return p.stdout.strip() or "unknown"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--update", action="store_true", help="write the counts as the new budget")
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        if os.environ.get("CI"):
            print("check-instructions: valgrind is not installed but CI is set (run scripts/ci-install.sh as root)", file=sys.stderr)
            return 1
        print("check-instructions: skipped (valgrind is not installed; scripts/ci-install.sh installs it)")
        return 0
    binary = build()
    counts = {f"{run} {profile}": count(binary, run, profile) for run, profile in RUNS}
    if args.update:
        budget = {
            "commit": commit(),
            "note": "instructions of crates/roost-core/examples/benchmark.rs under callgrind, release build; scripts/check-instructions.py",
            "runs": {k: {"instructions": n, "outcome": o} for k, (n, o) in counts.items()},
        }
        BUDGET.write_text(json.dumps(budget, indent=2) + "\n")
        print(f"check-instructions: wrote {BUDGET.relative_to(ROOT)}")
        return 0
    budget = json.loads(BUDGET.read_text())
    failed = False
    for key, (n, outcome) in counts.items():
        ref = budget["runs"].get(key)
        if ref is None:
            print(f"check-instructions: {key}: no budget (run with --update)")
            failed = True
            continue
        change = n / ref["instructions"] - 1
        line = f"{key}: {n:,} instructions, {change * 100:+.2f} % against the budget {ref['instructions']:,} (commit {budget['commit']})"
        if outcome != ref["outcome"]:
            print(f"FAIL {key}: the outcome differs from the budget's, so the counts are of different work:\n"
                  f"  now    {outcome}\n  budget {ref['outcome']}\n"
                  "  a model change: note it in CHANGELOG.md and run scripts/check-instructions.py --update")
            failed = True
        elif change > TOLERANCE:
            print(f"FAIL {line}: more than {TOLERANCE * 100:.0f} % over. Find where with callgrind "
                  "(docs/PERFORMANCE.md, How to reproduce); if the cost is deliberate, say why in the "
                  "commit and run scripts/check-instructions.py --update")
            failed = True
        elif change < -TOLERANCE:
            print(f"ok   {line}: more than {TOLERANCE * 100:.0f} % under; lower the budget with --update")
        else:
            print(f"ok   {line}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
