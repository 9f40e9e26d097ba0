#!/usr/bin/env bash
# flexcreep set-up: the ONE script every entry point (scripts/run.sh, scripts/test.sh,
# the Makefile, the Dockerfile, .ci/run) goes through.  Idempotent; a re-run with nothing
# changed does no apt and no pip work and takes a second or two.
#
#   1. Debian packages (FEniCSx/dolfinx, PETSc, SLEPc, gmsh, MPI, ...) via apt,
#      only if one of them is missing.
#   2. .venv created with --system-site-packages from /usr/bin/python3, so it sees
#      Debian's dolfinx and friends.
#   3. numpy pinned to the version Debian's dolfinx was built against.
#   4. pip install -e ".[test(,EXTRAS)]"   (extras from $FLEXCREEP_EXTRAS; pyvista is a dependency),
#      skipped when pyproject.toml, the extras and the pin are unchanged (stamp file).
#   5. check that .venv/bin/python can import dolfinx and flexcreep.
#   6. warm numba's cache of the compiled time step (multibody/compiled.py) and of the
#      compiled point kernels (materials/compiled.py: the Tresca return), so that no run
#      compiles them (tens of seconds); skipped when those files and numba are unchanged.
#   7. warm dolfinx's form cache with the forms of the default scene and the demos
#      (flexcreep warm), so that a first run is as fast as the second; skipped when
#      the forms' sources, the demos and dolfinx are unchanged.
#
# Environment knobs:
#   FLEXCREEP_EXTRAS       extra optional-dependency groups, comma/space separated
#   FLEXCREEP_DEB_EXTRAS   extra Debian packages, comma/space separated (.ci/run: ParaView's,
#                          for the pvpython test; a user needs none)
#
# Never use the first `python3` on PATH: it may be a pyenv/conda interpreter that cannot
# import Debian's dolfinx.  Everything here uses /usr/bin/python3 or .venv/bin/python.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

log() { printf '[setup] %s\n' "$*" >&2; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }

SYS_PY=/usr/bin/python3
VENV="$ROOT/.venv"
VPY="$VENV/bin/python"

# MPI as root (containers, CI): only for this process and its children.
if [ "$(id -u)" -eq 0 ]; then
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi

# ---------------------------------------------------------------------------------------
# 1. Debian release and packages.  THE place where per-release package lists live.
# ---------------------------------------------------------------------------------------
SUPPORTED_RELEASES="bookworm (Debian 12), trixie (Debian 13)"
[ -r /etc/os-release ] || die "/etc/os-release not found; flexcreep needs Debian: $SUPPORTED_RELEASES"
OS_ID="$(. /etc/os-release && printf '%s' "${ID:-}")"
CODENAME="$(. /etc/os-release && printf '%s' "${VERSION_CODENAME:-}")"
PRETTY="$(. /etc/os-release && printf '%s' "${PRETTY_NAME:-unknown}")"

COMMON_PKGS=(
    python3 python3-venv python3-pip
    python3-dolfinx-real python3-petsc4py-real python3-slepc4py-real
    python3-gmsh python3-mpi4py python3-scipy python3-matplotlib python3-sympy python3-pytest
    python3-pytest-xdist   # the serial test tier on every core (scripts/test.sh)
    python3-meshio python3-h5py
    python3-numba          # the compiled time step and point kernels (flexcreep/{multibody,materials}/compiled.py)
    libegl1 libegl-mesa0   # headless OpenGL (EGL) for the vtk wheel under pyvista: the pictures
    openmpi-bin make ca-certificates git
)
case "$OS_ID:$CODENAME" in
    debian:bookworm) DEB_PKGS=("${COMMON_PKGS[@]}") ;;   # Debian 12: dolfinx 0.5.2, numpy 1.24
    debian:trixie)   DEB_PKGS=("${COMMON_PKGS[@]}") ;;   # Debian 13: same package names
    *) die "unsupported OS release '$PRETTY' (ID=$OS_ID, VERSION_CODENAME=${CODENAME:-<none>}); supported: $SUPPORTED_RELEASES" ;;
esac
if [ -n "${FLEXCREEP_DEB_EXTRAS:-}" ]; then
    read -r -a _deb_extras <<<"${FLEXCREEP_DEB_EXTRAS//,/ }"
    for p in "${_deb_extras[@]}"; do
        [[ "$p" =~ ^[a-z0-9][a-z0-9.+-]*$ ]] || die "bad Debian package name '$p' in FLEXCREEP_DEB_EXTRAS='$FLEXCREEP_DEB_EXTRAS'"
        DEB_PKGS+=("$p")
    done
fi

changed=0    # 1 once this run installs or creates something (then step 5 verifies it)
missing=()   # one dpkg-query for all (a query each cost 0.2 s of every run)
installed=" $( { dpkg-query -W -f='${Package}=${Status}\n' "${DEB_PKGS[@]}" 2>/dev/null || true; } \
    | sed -n 's/=install ok installed$//p' | tr '\n' ' ') "
for p in "${DEB_PKGS[@]}"; do
    [[ "$installed" == *" $p "* ]] || missing+=("$p")
done

if [ "${#missing[@]}" -gt 0 ]; then
    log "Debian $CODENAME: missing packages: ${missing[*]}"
    if [ "$(id -u)" -eq 0 ]; then
        SUDO=()
    elif command -v sudo >/dev/null 2>&1; then
        SUDO=(sudo)
        log "not root: using sudo for apt-get"
    else
        die "packages missing (${missing[*]}) and you are neither root nor have sudo; as root run:
  apt-get update && apt-get install -y --no-install-recommends ${DEB_PKGS[*]}"
    fi
    log "apt-get update"
    "${SUDO[@]}" apt-get update -q || die "apt-get update failed (network? /etc/apt/sources.list*?)"
    log "apt-get install ${DEB_PKGS[*]}"
    "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive \
        apt-get install -y -q --no-install-recommends "${DEB_PKGS[@]}" \
        || die "apt-get install failed"
    changed=1
fi

[ -x "$SYS_PY" ] || die "$SYS_PY not found even though python3 is installed?"

# ---------------------------------------------------------------------------------------
# 2. The virtual environment (sees Debian's dist-packages).
# ---------------------------------------------------------------------------------------
venv_ok() {
    [ -x "$VPY" ] && [ -f "$VENV/pyvenv.cfg" ] \
        && grep -Eq '^home *= */usr/bin *$' "$VENV/pyvenv.cfg" \
        && grep -Eq '^include-system-site-packages *= *true *$' "$VENV/pyvenv.cfg" \
        && "$VPY" -c 'import sys' >/dev/null 2>&1
}
if [ -e "$VENV" ] && ! venv_ok; then
    log ".venv exists but was not made by this script from $SYS_PY with system site-packages (or is broken): recreating it"
    rm -rf "$VENV"
fi
if [ ! -e "$VENV" ]; then
    log "creating .venv ($SYS_PY -m venv --system-site-packages)"
    "$SYS_PY" -m venv --system-site-packages "$VENV" || die "could not create .venv (is python3-venv installed?)"
    changed=1
fi

# ---------------------------------------------------------------------------------------
# 3. Pin numpy to the one Debian's dolfinx/petsc4py were built against.
# ---------------------------------------------------------------------------------------
NUMPY_VERSION="$("$SYS_PY" -c 'import numpy; print(numpy.__version__)')" \
    || die "$SYS_PY cannot import numpy (python3-numpy should come with python3-dolfinx-real)"
CONSTRAINTS="$VENV/constraints.txt"
want_constraints="numpy==$NUMPY_VERSION"
if [ ! -f "$CONSTRAINTS" ] || [ "$(cat "$CONSTRAINTS")" != "$want_constraints" ]; then
    printf '%s\n' "$want_constraints" >"$CONSTRAINTS"
fi

# ---------------------------------------------------------------------------------------
# 4. pip install -e ".[test,EXTRAS]", skipped when nothing relevant changed.
# ---------------------------------------------------------------------------------------
extras="test"
if [ -n "${FLEXCREEP_EXTRAS:-}" ]; then
    read -r -a _extras <<<"${FLEXCREEP_EXTRAS//,/ }"
    for e in "${_extras[@]}"; do
        [[ "$e" =~ ^[A-Za-z0-9][A-Za-z0-9._-]*$ ]] || die "bad extra name '$e' in FLEXCREEP_EXTRAS='$FLEXCREEP_EXTRAS'"
        extras+=$'\n'"$e"
    done
fi
extras="$(printf '%s\n' "$extras" | sort -u | paste -sd, -)"
[ -f pyproject.toml ] || die "pyproject.toml not found in $ROOT"

STAMP="$VENV/.flexcreep-install.stamp"
want_stamp="$( { sha256sum pyproject.toml; printf 'extras=%s\nroot=%s\n' "$extras" "$ROOT"; cat "$CONSTRAINTS"; } | sha256sum | cut -d' ' -f1)"
have_stamp="$(cat "$STAMP" 2>/dev/null || true)"
if [ "$want_stamp" != "$have_stamp" ]; then
    log "pip install -e \".[$extras]\" -c .venv/constraints.txt"
    rm -f "$STAMP"
    "$VPY" -m pip install -q --disable-pip-version-check \
        -c "$CONSTRAINTS" -e ".[$extras]" \
        || die "pip install -e \".[$extras]\" failed (needs PyPI on the first run, or after pyproject.toml/FLEXCREEP_EXTRAS change)"
    printf '%s\n' "$want_stamp" >"$STAMP"
    changed=1
fi

# ---------------------------------------------------------------------------------------
# 5. Verify what this run installed or created (importing dolfinx costs 0.7 s: not on
#    every run of an environment that is already whole).
# ---------------------------------------------------------------------------------------
if [ "$changed" = 1 ] && ! err="$("$VPY" -c 'import dolfinx, flexcreep' 2>&1)"; then
    printf '%s\n' "$err" >&2
    rm -f "$STAMP"   # force pip to run again next time
    die "$VPY cannot import dolfinx and flexcreep (see the error above); try 'rm -rf .venv' and re-run scripts/setup.sh"
fi
# ---------------------------------------------------------------------------------------
# 6. Warm numba's on-disk cache of the compiled step and point kernels: importing a module
#    compiles its kernels (explicit signatures) into its __pycache__ (or NUMBA_CACHE_DIR).
# ---------------------------------------------------------------------------------------
KERNELS=("$ROOT/flexcreep/multibody/compiled.py" "$ROOT/flexcreep/materials/compiled.py")
NUMBA_STAMP="$VENV/.flexcreep-numba.stamp"
want_numba="$(stat -c '%Y %s' "${KERNELS[@]}") $(dpkg-query -W -f='${Version}' python3-numba) ${NUMBA_CACHE_DIR:-}"
if [ "$want_numba" != "$(cat "$NUMBA_STAMP" 2>/dev/null || true)" ]; then
    log "compiling the time-step and point kernels (numba, cached for every later run)"
    "$VPY" -c 'import flexcreep.multibody.compiled, flexcreep.materials.compiled' \
        || die "numba could not compile flexcreep/{multibody,materials}/compiled.py (see the error above)"
    printf '%s\n' "$want_numba" >"$NUMBA_STAMP"
fi
# ---------------------------------------------------------------------------------------
# 7. Warm dolfinx's cache of compiled forms (FFCx, in ${XDG_CACHE_HOME:-~/.cache}/fenics)
#    with the forms of the default scene and of every demo (flexcreep warm: each scene's
#    set-up and two steps), so that no first run compiles forms (8 s for the default scene);
#    skipped when the forms' sources (fem/, where every form is written, and the materials
#    and scenes whose numbers they hold), the demos, dolfinx and that folder are unchanged
#    (a change elsewhere costs at most a first run that compiles some forms).  A scene
#    that fails to warm is reported and tried again next time; it does not stop the set-up.
# ---------------------------------------------------------------------------------------
FORM_CACHE="${XDG_CACHE_HOME:-$HOME/.cache}/fenics"
FORMS_STAMP="$VENV/.flexcreep-forms.stamp"
want_forms="$( { find flexcreep/fem flexcreep/materials flexcreep/scene demos meshes -type f \
    \( -name '*.py' -o -name '*.toml' -o -name '*.msh' \) -not -path 'meshes/cache/*' | LC_ALL=C sort \
    | xargs -d '\n' sha256sum
    dpkg-query -W -f='${Version}' python3-dolfinx-real; printf '\n%s\n' "$FORM_CACHE"; } | sha256sum | cut -d' ' -f1)"
if [ ! -d "$FORM_CACHE" ] || [ "$want_forms" != "$(cat "$FORMS_STAMP" 2>/dev/null || true)" ]; then
    log "compiling the forms of the default scene and the demos (flexcreep warm, once: a few minutes)"
    rm -f "$FORMS_STAMP"
    if "$VENV/bin/flexcreep" warm demos/*.toml >&2; then
        printf '%s\n' "$want_forms" >"$FORMS_STAMP"
    else
        log "warning: some scenes were not warmed (see above); their first run compiles its forms"
    fi
fi
log "ok: .venv ready (Debian $CODENAME, numpy $NUMPY_VERSION, extras [$extras])"
