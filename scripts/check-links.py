#!/usr/bin/env python3
"""Checks that every relative link in the project's Markdown (README.md,
ARCHITECTURE.md, CHANGELOG.md, docs/, python/README.md, scripts/) resolves:
the file or folder exists, and a `#fragment` names a heading of the target
(GitHub's anchors: lower case, punctuation dropped, spaces as hyphens).
Links to other sites are not fetched (CI has no internet); they must at
least be well formed.

    scripts/check-links.py          # exit 1, listing every broken link
"""

import re
import sys
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"(?<!\!)\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)|<(https?://[^>]+)>")
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^(```|~~~)")


def markdown_files():
    for name in ["README.md", "ARCHITECTURE.md", "CHANGELOG.md", "python/README.md"]:
        p = ROOT / name
        if p.exists():
            yield p
    for folder in ["docs", "scripts"]:
        yield from sorted((ROOT / folder).rglob("*.md"))


def text_outside_code(path):
    """The lines of a Markdown file with fenced code blocks and inline code
    blanked, so that code is never read as links."""
    out, fenced = [], False
    for line in path.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line.strip()):
            fenced = not fenced
            out.append("")
            continue
        out.append("" if fenced else re.sub(r"`[^`]*`", "", line))
    return out


def slug(heading):
    """GitHub's anchor of a heading."""
    text = re.sub(r"<[^>]+>", "", heading).strip().lower()
    text = re.sub(r"[`*_~]", "", text)
    kept = "".join(
        c for c in text
        if c in " -" or unicodedata.category(c)[0] in "LN"
    )
    return kept.replace(" ", "-")


def headings(path):
    """The heading lines of a Markdown file outside fenced code, with
    their inline code kept (GitHub's anchors keep the code's text)."""
    fenced = False
    for line in path.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line.strip()):
            fenced = not fenced
        elif not fenced:
            yield line


def anchors(path):
    seen, out = {}, set()
    for line in headings(path):
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        s = slug(m.group(1))
        n = seen.get(s, 0)
        seen[s] = n + 1
        out.add(s if n == 0 else f"{s}-{n}")
    # Explicit anchors: <a id="x"></a> or <a name="x">.
    for m in re.finditer(r"<a\s+(?:id|name)=\"([^\"]+)\"", path.read_text(encoding="utf-8")):
        out.add(m.group(1))
    return out


def main():
    broken = []
    checked = 0
    cache = {}
    for md in markdown_files():
        for n, line in enumerate(text_outside_code(md), 1):
            targets = [m.group(1) or m.group(2) for m in LINK.finditer(line)]
            targets += [m.group(1) for m in IMAGE.finditer(line)]
            for target in targets:
                checked += 1
                where = f"{md.relative_to(ROOT)}:{n}"
                if re.match(r"^[a-z]+:", target):
                    if not re.match(r"^(https?://[^\s/]+\.[^\s]+|mailto:.+@.+)$", target):
                        broken.append(f"{where}: {target}: not a well-formed address")
                    continue
                path_part, _, fragment = target.partition("#")
                dest = (md.parent / path_part).resolve() if path_part else md
                if not dest.exists():
                    broken.append(f"{where}: {target}: {dest.relative_to(ROOT) if ROOT in dest.parents else dest} does not exist")
                    continue
                if fragment and dest.suffix == ".md":
                    if dest not in cache:
                        cache[dest] = anchors(dest)
                    if fragment not in cache[dest]:
                        broken.append(f"{where}: {target}: no heading #{fragment} in {dest.relative_to(ROOT)}")
    if broken:
        print("check-links: broken links:\n  " + "\n  ".join(broken))
        return 1
    print(f"check-links: {checked} links in the Markdown files resolve")
    return 0


if __name__ == "__main__":
    sys.exit(main())
