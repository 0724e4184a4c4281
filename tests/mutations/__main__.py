"""``python tests/mutations [NAME ...]``: run every mutation (or those named), one line each."""

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from mutations import MUTATIONS, run  # noqa: E402

chosen = [m for m in MUTATIONS if not sys.argv[1:] or m.name in sys.argv[1:]]
survived = 0
for m in chosen:
    with tempfile.TemporaryDirectory() as tmp:
        rc = run(m, Path(tmp)).returncode
    survived += rc != 1
    print(f"{'caught  ' if rc == 1 else f'SURVIVED (pytest exit {rc})'}  {m.name}", flush=True)
sys.exit(1 if survived else 0)
