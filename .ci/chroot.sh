#!/usr/bin/env bash
# Minimal-Debian chroot for "does a brand-new Debian user's set-up work?" checks.
#
#   bash .ci/chroot.sh CODENAME DIR                         # build DIR (if not built yet)
#   bash .ci/chroot.sh CODENAME DIR --rebuild               # throw DIR away, build anew
#   bash .ci/chroot.sh CODENAME DIR -- 'cd /root && ls'     # ... and run a bash command in it
#   bash .ci/chroot.sh CODENAME DIR --copy-repo /root/flexcreep -- \
#        'cd /root/flexcreep && bash scripts/setup.sh'      # fresh copy of this work tree first
#
# CODENAME: bookworm (Debian 12), trixie (Debian 13), ...   DIR: outside the repo.
# Needs root.  The build is `debootstrap --variant=minbase` (no python3, make or git in
# it: that is the point) and is reused while DIR/.flexcreep-chroot-complete exists.
#
# Running a command: /proc, /sys, /dev (bind), /dev/pts (bind) and a fresh tmpfs on
# /dev/shm are mounted; the host's network settings are copied in (/etc/resolv.conf,
# /etc/hosts, and the locally added CA certificates in /usr/local/share/ca-certificates
# that a TLS-intercepting proxy on the host's network may need; CHROOT_HOST_CAS=0 skips
# those); and the command runs as root via
# `chroot DIR /bin/bash -lc CMD` with a clean environment (HOME=/root, standard PATH,
# LANG=C.UTF-8, plus CI and FLEXCREEP_* if set) and no stdin, like CI.  A single CMD
# argument is a bash script; several arguments are quoted and run as one command.
# Everything is unmounted again on exit (trap), also on failure or Ctrl-C; leftover
# processes inside the chroot are ended first.  The exit status is the command's.
#
# --copy-repo DEST copies this repository's work tree (without .venv, out, bench-out,
# caches, *.egg-info) to DIR/DEST, replacing what was there: a fresh checkout as a new user
# would have it.
#
# Env: DEBIAN_MIRROR (default http://deb.debian.org/debian),
#      DEBIAN_SECURITY_MIRROR (default http://deb.debian.org/debian-security).
set -euo pipefail

say() { printf '[chroot] %s\n' "$*" >&2; }
die() { printf '[chroot] ERROR: %s\n' "$*" >&2; exit 2; }
usage() { sed -n '2,10p' "${BASH_SOURCE[0]}" >&2; exit 2; }

[ "$#" -ge 2 ] || usage
CODENAME="$1"; DIR_ARG="$2"; shift 2
COPY_DEST=""
REBUILD=0
CMD=()
while [ "$#" -gt 0 ]; do
    case "$1" in
        --copy-repo) [ "$#" -ge 2 ] || usage; COPY_DEST="$2"; shift 2 ;;
        --rebuild) REBUILD=1; shift ;;
        --) shift; CMD=("$@"); break ;;
        *) usage ;;
    esac
done

[[ "$CODENAME" =~ ^[a-z]+$ ]] || die "bad CODENAME '$CODENAME'"
[ "$(id -u)" -eq 0 ] || die "must run as root (debootstrap, mount, chroot)"
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mkdir -p "$DIR_ARG"
DIR="$(cd "$DIR_ARG" && pwd -P)"
case "$DIR" in
    /|/bin|/boot|/dev|/etc|/home|/lib*|/proc|/root|/run|/sbin|/sys|/tmp|/usr|/var|/work)
        die "refusing to use '$DIR' as chroot directory" ;;
esac
case "$DIR/" in
    "$REPO"/*) die "chroot directory '$DIR' is inside the repository '$REPO'; put it outside" ;;
esac
if [ -n "$COPY_DEST" ]; then
    case "$COPY_DEST" in
        /?*) ;;
        *) die "--copy-repo needs an absolute path inside the chroot, not '$COPY_DEST'" ;;
    esac
    [[ "$COPY_DEST" != *..* ]] || die "--copy-repo path must not contain '..'"
fi
STAMP="$DIR/.flexcreep-chroot-complete"

# One user of DIR at a time (mounts are per invocation).
exec 9>"$DIR.lock"
flock -w 600 9 || die "another .ci/chroot.sh holds $DIR.lock"

mounts_under() {  # mount points at or below DIR, deepest last
    awk -v d="$DIR" '$5 == d || index($5, d "/") == 1 { print $5 }' /proc/self/mountinfo
}

MOUNTED=()
cleanup() {
    local rc=$? pids p i tries
    # End processes still running inside the chroot (e.g. stray MPI daemons).
    for tries in 1 2 3; do
        pids=()
        for p in /proc/[0-9]*; do
            [ "$(readlink "$p/root" 2>/dev/null)" = "$DIR" ] && pids+=("${p#/proc/}")
        done
        [ "${#pids[@]}" -eq 0 ] && break
        say "ending ${#pids[@]} leftover process(es) in the chroot: ${pids[*]}"
        if [ "$tries" -lt 3 ]; then kill -TERM "${pids[@]}" 2>/dev/null || true
        else kill -KILL "${pids[@]}" 2>/dev/null || true; fi
        sleep 2
    done
    for ((i = ${#MOUNTED[@]} - 1; i >= 0; i--)); do
        umount "${MOUNTED[i]}" 2>/dev/null || umount -l "${MOUNTED[i]}" 2>/dev/null \
            || say "WARNING: could not unmount ${MOUNTED[i]}"
    done
    MOUNTED=()
    if [ -n "$(mounts_under)" ]; then
        say "WARNING: still mounted under $DIR:"; mounts_under >&2
        [ "$rc" -ne 0 ] || rc=3
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# ---------------------------------------------------------------------------------------
# Build.
# ---------------------------------------------------------------------------------------
if [ "$REBUILD" = 1 ] && [ -f "$STAMP" ]; then
    say "--rebuild: discarding the chroot in $DIR"
    rm -f "$STAMP"
fi
if [ ! -f "$STAMP" ]; then
    [ -z "$(mounts_under)" ] || die "something is mounted under $DIR; unmount it first: $(mounts_under | tr '\n' ' ')"
    if ! command -v debootstrap >/dev/null 2>&1; then
        say "installing debootstrap"
        apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends debootstrap \
            || die "could not install debootstrap"
    fi
    if [ -n "$(ls -A "$DIR")" ]; then
        say "$DIR holds no completed chroot (unfinished, or --rebuild): removing its contents"
        rm -rf --one-file-system "$DIR"
        mkdir -p "$DIR"
    fi
    MIRROR="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
    SECURITY="${DEBIAN_SECURITY_MIRROR:-http://deb.debian.org/debian-security}"
    say "debootstrap --variant=minbase $CODENAME $DIR $MIRROR"
    t0=$SECONDS
    debootstrap --variant=minbase "$CODENAME" "$DIR" "$MIRROR" >"$DIR.debootstrap.log" 2>&1 || {
        tail -n 30 "$DIR.debootstrap.log" >&2
        die "debootstrap failed (full log: $DIR.debootstrap.log)"
    }
    # The sources a stock Debian install (or the debian:CODENAME image) has.
    cat >"$DIR/etc/apt/sources.list" <<EOF
deb $MIRROR $CODENAME main
deb $MIRROR $CODENAME-updates main
deb $SECURITY $CODENAME-security main
EOF
    # No service may start inside the chroot during apt-get install.
    printf '#!/bin/sh\nexit 101\n' >"$DIR/usr/sbin/policy-rc.d"
    chmod 755 "$DIR/usr/sbin/policy-rc.d"
    date -u +%FT%TZ >"$STAMP"
    say "built $CODENAME chroot in $((SECONDS - t0)) s"
else
    say "reusing $CODENAME chroot $DIR (built $(cat "$STAMP"))"
fi

# ---------------------------------------------------------------------------------------
# Fresh copy of the work tree.
# ---------------------------------------------------------------------------------------
if [ -n "$COPY_DEST" ]; then
    dest="$DIR$COPY_DEST"
    [ -z "$(mounts_under | awk -v d="$dest" '$0 == d || index($0, d "/") == 1')" ] || die "something is mounted under $dest"
    rm -rf --one-file-system "$dest"
    mkdir -p "$dest"
    tar -C "$REPO" -cf - \
        --exclude=./.venv --exclude=./out --exclude=./bench-out --exclude=./meshes/cache \
        --exclude=__pycache__ --exclude=.pytest_cache --exclude='*.egg-info' . \
        | tar -C "$dest" -xf -
    say "copied work tree $REPO -> $COPY_DEST ($(du -sh "$dest" | cut -f1))"
fi

[ "${#CMD[@]}" -gt 0 ] || exit 0

# ---------------------------------------------------------------------------------------
# Run a command inside.
# ---------------------------------------------------------------------------------------
mnt() {  # mnt TARGET mount-args...
    local target="$1"; shift
    mkdir -p "$target"
    mount "$@" "$target"
    MOUNTED+=("$target")
}
mnt "$DIR/proc" -t proc proc
mnt "$DIR/sys" -t sysfs -o ro sysfs
mnt "$DIR/dev" --bind /dev
mount --make-private "$DIR/dev"      # nothing mounted below DIR/dev reaches the host's /dev
mnt "$DIR/dev/pts" --bind /dev/pts
mnt "$DIR/dev/shm" -t tmpfs -o mode=1777,nosuid,nodev tmpfs
rm -f "$DIR/etc/resolv.conf"
cp -L /etc/resolv.conf "$DIR/etc/resolv.conf"
# minbase has no /etc/hosts: without it the host name does not resolve and every MPI_Init
# waits ~5 s for DNS.
[ -f /etc/hosts ] && cp -L /etc/hosts "$DIR/etc/hosts"
if [ "${CHROOT_HOST_CAS:-1}" != 0 ] && compgen -G '/usr/local/share/ca-certificates/*.crt' >/dev/null; then
    mkdir -p "$DIR/usr/local/share/ca-certificates"
    cp /usr/local/share/ca-certificates/*.crt "$DIR/usr/local/share/ca-certificates/"
    # Picked up by ca-certificates' postinst when setup.sh installs it; refresh if present.
    if [ -x "$DIR/usr/sbin/update-ca-certificates" ]; then
        chroot "$DIR" /usr/sbin/update-ca-certificates >/dev/null 2>&1 \
            || say "WARNING: update-ca-certificates failed in the chroot"
    fi
fi

if [ "${#CMD[@]}" -eq 1 ]; then
    script="${CMD[0]}"
else
    script="$(printf '%q ' "${CMD[@]}")"
fi
envv=(HOME=/root USER=root LOGNAME=root SHELL=/bin/bash LANG=C.UTF-8
      PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin)
[ -n "${TERM:-}" ] && envv+=("TERM=$TERM")
for name in $(compgen -e); do
    case "$name" in CI|FLEXCREEP_*) envv+=("$name=${!name}") ;; esac
done
say "running in $CODENAME chroot: $script"
set +e
env -i "${envv[@]}" chroot "$DIR" /bin/bash -lc "cd /root && $script" </dev/null
rc=$?
set -e
say "command exited $rc"
exit "$rc"
