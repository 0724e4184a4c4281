"""Fill the generated blocks of the README, the docs and bench/RESULTS.md from their sources, and
copy the committed figures.

A block is

    <!-- BEGIN generated: results/tables/summary.md -->
    ...a copy of the file named in the marker (a path relative to the repository root)...
    <!-- END generated -->

    python scripts/sync_readme.py [--check] [FILE ...]

With no FILE: every file of DEFAULT_FILES, and the figures of FIGURES (each copied when its
source exists). With FILEs: those files only. Run after a default reproduction; a block whose
source is missing is left as it was, and so is a figure copy, and each is named on stderr.
`--check` writes nothing and exits 1 when a file would change or a figure copy differs from its
source (naming each); unbalanced or nested markers are an error either way.
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
# the files whose blocks are filled when none are named (globs, relative to the repository root)
DEFAULT_FILES = ("README.md", "docs/*.md", "bench/RESULTS.md")
# figure of the default run -> its committed copy (relative to the repository root)
FIGURES = {
    "results/figures/rule_graph.png": "docs/img/rule_graph.png",
    "results/figures/grasps_on_map.png": "docs/img/grasps_on_map.png",
    "results/figures/challenge_twins.png": "docs/img/challenge_twins.png",
}
BEGIN = re.compile(r"<!-- BEGIN generated: (?P<src>\S+) -->")
END = "<!-- END generated -->"
BLOCK = re.compile(r"(<!-- BEGIN generated: (?P<src>\S+) -->\n)(?P<body>.*?)(<!-- END generated -->)", re.S)


class Filled:
    """A filled text; ``missing``: the sources not found and ``nested``: those that hold markers
    themselves (their blocks kept as they were)."""

    def __init__(self, text: str):
        self.text, self.missing, self.nested = text, [], []


def fill(text: str, root: Path) -> Filled:
    """``text`` with every block replaced by its source file under ``root``."""
    out = Filled(text)

    def one(m: re.Match) -> str:
        src = root / m["src"]
        if not src.is_file():
            out.missing.append(m["src"])
            return m[0]
        body = src.read_text()
        if BEGIN.search(body) or END in body:
            out.nested.append(m["src"])
            return m[0]
        return m[1] + body.rstrip("\n") + "\n" + m[4]

    out.text = BLOCK.sub(one, text)
    return out


def sync(text: str, root: Path) -> tuple[str, list[str]]:
    """The text with every block replaced by its source file; and the sources missing."""
    filled = fill(text, root)
    return filled.text, filled.missing


def marker_errors(text: str) -> list[str]:
    """Unbalanced or nested markers, as 'line N: what' (empty when every BEGIN has its END)."""
    errors, open_at = [], None
    for n, line in enumerate(text.splitlines(), 1):
        if BEGIN.search(line):
            if open_at is not None:
                errors.append(f"line {n}: BEGIN inside the block opened on line {open_at}")
            open_at = n
        elif END in line:
            if open_at is None:
                errors.append(f"line {n}: END without a BEGIN")
            open_at = None
    if open_at is not None:
        errors.append(f"line {open_at}: BEGIN without an END")
    return errors


def default_files(root: Path = REPO) -> list[Path]:
    """The files of DEFAULT_FILES that exist under ``root``, in that order."""
    return [p for pattern in DEFAULT_FILES for p in sorted(root.glob(pattern)) if p.is_file()]


def figure_status(root: Path = REPO) -> dict[str, str]:
    """{copy: 'same' | 'differs' | 'no source'} for every figure of FIGURES."""
    status = {}
    for src, dst in FIGURES.items():
        s, d = root / src, root / dst
        if not s.is_file():
            status[dst] = "no source"
        else:
            status[dst] = "same" if d.is_file() and d.read_bytes() == s.read_bytes() else "differs"
    return status


def run(files: list[Path] | None, root: Path = REPO, check: bool = False) -> int:
    """Fill ``files`` (None: the default set and the figures) under ``root``; 0 when nothing was
    wrong (with ``check``: also nothing out of date), else 1."""
    figures = files is None
    files = default_files(root) if files is None else files
    rc = 0
    for path in files:
        name = path.relative_to(root) if path.is_relative_to(root) else path
        text = path.read_text()
        if errors := marker_errors(text):
            print(f"{name}: markers: {'; '.join(errors)} (file left as it was)", file=sys.stderr)
            rc = 1
            continue
        filled = fill(text, root)
        for src in filled.missing:
            print(f"{name}: not found, block left as it was: {src}", file=sys.stderr)
        for src in filled.nested:
            print(f"{name}: {src} holds generated markers itself, block left as it was", file=sys.stderr)
            rc = 1
        if filled.text != text:
            if check:
                print(f"{name}: out of date", file=sys.stderr)
                rc = 1
            else:
                path.write_text(filled.text)
                print(f"{name}: updated", file=sys.stderr)
    if figures:
        for dst, state in figure_status(root).items():
            src = next(s for s, d in FIGURES.items() if d == dst)
            if state == "no source":
                print(f"not found, figure left as it was: {src}", file=sys.stderr)
            elif state == "differs" and check:
                print(f"{dst}: differs from {src}", file=sys.stderr)
                rc = 1
            elif state == "differs":
                (root / dst).parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(root / src, root / dst)
                print(f"{dst}: copied from {src}", file=sys.stderr)
    return rc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 when anything is out of date")
    ap.add_argument("files", nargs="*", type=Path, help="files to fill (default: DEFAULT_FILES and FIGURES)")
    args = ap.parse_args(argv)
    files = [p.resolve() for p in args.files] or None
    return run(files, REPO, args.check)


if __name__ == "__main__":
    sys.exit(main())
