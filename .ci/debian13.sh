#!/usr/bin/env bash
# The Debian 13 tier of CI: dolfinx 0.9 in a debootstrap chroot that this script builds
# (kept in FLEXCREEP_TRIXIE_CHROOT between runs on one machine; built from scratch when
# absent, and set up again each run by the same scripts/setup.sh a user runs). A fresh copy
# of this work tree runs the whole suite there (serial and MPI tiers), then writes the
# cross-version results that the host compares with its own (tests/project/test_cross_version.py).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CHROOT="${FLEXCREEP_TRIXIE_CHROOT:-/var/cache/flexcreep/chroot-trixie}"
t0=$SECONDS
# Open MPI's session folders left in the kept chroot's /tmp by earlier runs' killed mpiruns
# (tests end some on purpose): a new mpirun whose pid matches one fails in prte_init ("Exists")
if [ -d "$CHROOT/tmp" ]; then rm -rf "$CHROOT"/tmp/prterun.* "$CHROOT"/tmp/ompi.*; fi
bash "$ROOT/.ci/chroot.sh" trixie "$CHROOT" --copy-repo /root/flexcreep -- '
    set -e
    cd /root/flexcreep
    s=$SECONDS; bash scripts/setup.sh; echo "[debian13] set-up: $((SECONDS - s)) s"
    s=$SECONDS; bash scripts/test.sh; echo "[debian13] tests: $((SECONDS - s)) s"
    rm -rf /root/cross-results
    bash .ci/cross_version_results.sh /root/cross-results'
echo "[debian13] tier: $((SECONDS - t0)) s (chroot $CHROOT)"

echo "==================== flexcreep: Debian 12 (host) against Debian 13 (chroot) ===================="
FLEXCREEP_OTHER_RESULTS="$CHROOT/root/cross-results" \
    "$ROOT/.venv/bin/python" -m pytest -q -p no:cacheprovider "$ROOT/tests/project/test_cross_version.py"
