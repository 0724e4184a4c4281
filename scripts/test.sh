#!/usr/bin/env bash
# Set up (if needed), run the unit tests, then the whole DAG on the ten-object CI subset.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export PATH="$PWD/.venv/bin:$PATH"
python -m pytest "$@"
