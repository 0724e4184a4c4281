#!/usr/bin/env bash
# Idempotent set-up: creates .venv with the pinned stack when it is missing or the pins changed.
# Usage: bash scripts/setup.sh        (sourced by reproduce.sh and test.sh)
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3.11}
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3
"$PYTHON" - <<'PY' || { echo "phygrasp needs Python 3.11" >&2; exit 1; }
import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)
PY

stamp=.venv/.phygrasp-setup
want=$(cat pyproject.toml requirements/constraints.txt requirements/no-deps.txt | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && .venv/bin/python -c "import phygrasp" 2>/dev/null; then
  exit 0
fi

echo "[setup] installing the pinned stack into .venv (first run takes ~2-3 min)" >&2
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
# torch is pinned in the constraints file of the SAME resolve, so no CUDA build is ever pulled.
# (The grep drops pip's per-package notes about this machine's unused local index folders.)
quiet() { "$@" 2>&1 | { grep -v "^WARNING: Location 'file:" || true; }; }
quiet .venv/bin/python -m pip install -q --disable-pip-version-check \
  -c requirements/constraints.txt -e ".[test]"
quiet .venv/bin/python -m pip install -q --disable-pip-version-check --no-deps -r requirements/no-deps.txt
echo "$want" > "$stamp"
echo "[setup] done" >&2
