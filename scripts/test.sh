#!/usr/bin/env bash
# flexcreep test suite: set-up, then two tiers.
#   serial tier : pytest -q -n W tests [ARGS...]     (one MPI rank per test; W pytest-xdist
#                 workers, one per core, FLEXCREEP_TEST_WORKERS to change, 0 = in-process;
#                 ARGS go to this tier only, e.g. -m "not slow" to skip the long tests)
#   MPI tier    : mpirun -n 2 pytest -q -m mpi tests  (collective-safe tests on 2 ranks;
#                 rank 0's output is shown, other ranks' output is shown only on failure)
# Exits non-zero if either tier fails.  FLEXCREEP_MPI_TIMEOUT (seconds, default 1800)
# bounds the MPI tier so that a deadlock cannot hang CI.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
cd "$ROOT"

if [ "$(id -u)" -eq 0 ]; then
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi

VPY="$ROOT/.venv/bin/python"
status=0

workers="${FLEXCREEP_TEST_WORKERS:-$(nproc)}"
[[ "$workers" =~ ^[0-9]+$ ]] || { echo "FLEXCREEP_TEST_WORKERS='$workers' is not allowed: need a whole number (0 = no workers)" >&2; exit 2; }
echo "==================== flexcreep tests: serial tier (pytest -q -n $workers tests${*:+ $*}) ===================="
set +e
# Files go whole to one worker (--dist loadfile), so a module's expensive fixture runs once.
"$VPY" -m pytest -q -n "$workers" --dist loadfile tests "$@"
rc=$?
set -e
case "$rc" in
    0) serial="passed" ;;
    5) serial="FAILED (no tests collected, pytest exit 5)"; status=1 ;;
    *) serial="FAILED (pytest exit $rc)"; status=1 ;;
esac

echo "==================== flexcreep tests: MPI tier (mpirun -n 2 pytest -q -m mpi tests) ===================="
# mpirun gives the ranks a pty, so pytest would colour its output even in a CI log.
if [ -t 1 ]; then color=yes; else color=no; fi
logdir="$(mktemp -d "${TMPDIR:-/tmp}/flexcreep-mpi.XXXXXX")"
trap 'rm -rf "$logdir"' EXIT
set +e
# Every rank runs the same pytest; ranks other than 0 write to a log file so that the
# console (and CI's reading of the closing "N passed" line) shows rank 0 only.
timeout --foreground --kill-after=30 "${FLEXCREEP_MPI_TIMEOUT:-1800}" \
    mpirun -n 2 --oversubscribe \
    bash -c 'r="${OMPI_COMM_WORLD_RANK:-${PMI_RANK:-0}}"
             if [ "$r" != 0 ]; then exec >"$0/rank$r.log" 2>&1; fi
             exec "$@"' "$logdir" \
    "$VPY" -m pytest -q -m mpi -p no:cacheprovider --color="$color" tests </dev/null
rc=$?
set -e
case "$rc" in
    0) mpi="passed" ;;
    5) mpi="FAILED (no MPI tests collected: nothing marked @pytest.mark.mpi, pytest exit 5)"; status=1 ;;
    124|137) mpi="FAILED (timed out after ${FLEXCREEP_MPI_TIMEOUT:-1800} s)"; status=1 ;;
    *) mpi="FAILED (exit $rc)"; status=1 ;;
esac
if [ "$rc" -ne 0 ]; then
    for f in "$logdir"/rank*.log; do
        [ -e "$f" ] || continue
        echo "---------- output of $(basename "$f" .log) (last 60 lines) ----------"
        tail -n 60 "$f"
    done
fi

echo "==================== flexcreep tests: serial tier $serial; MPI tier $mpi ===================="
exit "$status"
