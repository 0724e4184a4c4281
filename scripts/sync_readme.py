"""Copy generated files into the README between their markers:

    <!-- BEGIN generated: results/tables/summary.md -->
    ...
    <!-- END generated -->

Run after a default reproduction (`python scripts/sync_readme.py`); a missing source file leaves
its block as it was and says so. `--check` exits 1 when a block differs from its file.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"(<!-- BEGIN generated: (?P<src>\S+) -->\n)(?P<body>.*?)(<!-- END generated -->)", re.S)


def sync(text: str, root: Path) -> tuple[str, list[str]]:
    """The README text with every block replaced by its source file; and the sources missing."""
    missing: list[str] = []

    def fill(m: re.Match) -> str:
        src = root / m["src"]
        if not src.is_file():
            missing.append(m["src"])
            return m[0]
        return m[1] + src.read_text().rstrip("\n") + "\n" + m[4]

    return BLOCK.sub(fill, text), missing


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="only report whether the README is in sync")
    args = ap.parse_args()
    readme = REPO / "README.md"
    text = readme.read_text()
    new, missing = sync(text, REPO)
    for m in missing:
        print(f"not found, block left as it was: {m}", file=sys.stderr)
    if args.check:
        return int(new != text)
    readme.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
