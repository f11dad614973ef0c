#!/usr/bin/env python3
"""Checks the workspace's declared MSRV (`rust-version` in Cargo.toml)
against every dependency a build needs.

Only one Rust toolchain exists on the project's machines, so the MSRV
cannot be checked by building with an old compiler. Instead this reads the
`rust-version` each locked dependency declares (from the registry sources
cargo has already downloaded: `cargo metadata --offline`) and follows the
dependency graph from the workspace members over normal and build edges
only (dev-dependencies are not needed to build roost). It fails naming
every crate that declares a newer Rust than the workspace does.

    scripts/check-msrv.py            # after a build, as .ci/run does
"""

import json
import subprocess
import sys


def version(text):
    """'1.85' or '1.85.0' as a comparable tuple (1, 85, 0)."""
    parts = [int(p) for p in text.strip().split(".")]
    return tuple(parts + [0] * (3 - len(parts)))


def host_triple():
    out = subprocess.run(["rustc", "-vV"], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        if line.startswith("host:"):
            return line.split(":", 1)[1].strip()
    raise SystemExit("check-msrv: cannot tell the host triple from rustc -vV")


def build_roots(meta, nodes):
    """The workspace members a user builds: all but test-support crates,
    those that other members use only as a dev-dependency (roost-testkit)."""
    members = set(meta["workspace_members"])
    edge_kinds = {m: set() for m in members}
    for m in members:
        for dep in nodes[m]["deps"]:
            if dep["pkg"] in members:
                edge_kinds[dep["pkg"]] |= {k["kind"] for k in dep["dep_kinds"]}
    return [m for m in members if edge_kinds[m] != {"dev"}]


def needed_packages(meta):
    """Ids of the packages a build of the workspace members needs."""
    nodes = {n["id"]: n for n in meta["resolve"]["nodes"]}
    todo = build_roots(meta, nodes)
    seen = set()
    while todo:
        pid = todo.pop()
        if pid in seen:
            continue
        seen.add(pid)
        for dep in nodes[pid]["deps"]:
            kinds = {k["kind"] for k in dep["dep_kinds"]}
            # kind None is a normal dependency.
            if kinds & {None, "build"}:
                todo.append(dep["pkg"])
    return seen


def main():
    meta = json.loads(
        subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--offline", "--locked",
             "--filter-platform", host_triple()],
            check=True, capture_output=True, text=True,
        ).stdout
    )
    packages = {p["id"]: p for p in meta["packages"]}
    members = [packages[i] for i in meta["workspace_members"]]
    declared = {p.get("rust_version") for p in members}
    if None in declared or len(declared) != 1:
        names = ", ".join(f"{p['name']} ({p.get('rust_version')})" for p in members)
        raise SystemExit(f"check-msrv: every workspace member must declare one rust-version; found {names}")
    msrv = declared.pop()
    needed = needed_packages(meta)
    too_new = sorted(
        (version(p["rust_version"]), p["name"], p["version"], p["rust_version"])
        for i, p in packages.items()
        if i in needed and p.get("rust_version") and version(p["rust_version"]) > version(msrv)
    )
    if too_new:
        lines = "\n".join(f"  {name} {ver} declares rust-version {rv}" for _, name, ver, rv in too_new)
        raise SystemExit(
            f"check-msrv: the workspace declares rust-version {msrv}, but these dependencies "
            f"of a build need more:\n{lines}\nRaise rust-version in Cargo.toml (and README), "
            "or pin older versions in Cargo.lock (cargo update -p NAME --precise VERSION)."
        )
    external = sum(1 for i in needed if packages[i]["source"])
    print(f"check-msrv: rust-version {msrv} covers all {external} dependencies a build needs")


if __name__ == "__main__":
    sys.exit(main())
