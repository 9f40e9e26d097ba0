#!/usr/bin/env bash
# Run flexcreep after making sure the environment is set up.
#   bash scripts/run.sh                               # default scene -> out/paper_arm
#   bash scripts/run.sh run demos/X.toml --out out/x  # any flexcreep command line
# Arguments are passed to the `flexcreep` CLI unchanged and relative paths in them are
# resolved from the directory you call this from (normally the repo root).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"

if [ "$(id -u)" -eq 0 ]; then
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi

if [ "$#" -eq 0 ]; then
    set -- run --out "$ROOT/out/paper_arm"
fi
exec "$ROOT/.venv/bin/flexcreep" "$@"
