#!/usr/bin/env bash
# Set up (if needed) and run the default reproduction: snakemake --cores 2 on config.yaml.
# Extra arguments go to snakemake, e.g. `bash scripts/reproduce.sh --forcerun sample_materials`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/snakemake --cores "${CORES:-2}" "$@"
