#!/usr/bin/env bash
# Build (once) a Debian 13 "trixie" root with Debian's Blender, Xvfb, xdotool and ImageMagick,
# for the real-Blender test (tests/real_blender). Needs root (debootstrap, chroot, mount).
#
#   bash scripts/real_blender/make_root.sh        -> prints the root's path on its last line
#
# The root lives in a cache folder outside the checkout (EA_CACHE, default /var/cache/emotional-avatar)
# so later runs on the same machine reuse it; a fresh machine builds it (about 1 min + 3-4 min).
set -euo pipefail

CACHE=${EA_CACHE:-/var/cache/emotional-avatar}
# Debian's blender does not bundle numpy as blender.org's builds do, nor depend on it: Debian users
# install python3-numpy (the README says so); the extension's wheels never carry numpy.
PACKAGES="blender python3-numpy xvfb xauth xdotool imagemagick x11-utils libgl1-mesa-dri fonts-dejavu-core"
STAMP="trixie v2: $PACKAGES"
ROOTFS=$CACHE/trixie-blender
MIRROR=${EA_DEBIAN_MIRROR:-http://deb.debian.org/debian}

log() { echo "== real-blender root: $*" >&2; }

if [ -f "$ROOTFS/.ready" ] && [ "$(cat "$ROOTFS/.ready")" = "$STAMP" ] && [ -x "$ROOTFS/usr/bin/blender" ]; then
  log "reusing $ROOTFS"; echo "$ROOTFS"; exit 0
fi
if [ "$(id -u)" != 0 ]; then
  echo "error: building the real-Blender root needs root (debootstrap, chroot)" >&2; exit 1
fi
if ! command -v debootstrap >/dev/null; then
  log "installing debootstrap"
  apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null
fi

mkdir -p "$CACHE"
work=$ROOTFS.partial
cleanup() { umount -R -l "$work/proc" 2>/dev/null || true; umount -R -l "$work/dev" 2>/dev/null || true; }
trap cleanup EXIT
cleanup; rm -rf "$work"
if [ -f "$ROOTFS/.base" ]; then
  log "updating the packages of $ROOTFS"          # the base system is kept, only packages change
  mv "$ROOTFS" "$work"
else
  t0=$(date +%s)
  log "debootstrap trixie into $work"
  debootstrap --variant=minbase trixie "$work" "$MIRROR" > "$CACHE/debootstrap.log" 2>&1 \
    || { tail -20 "$CACHE/debootstrap.log" >&2; echo "error: debootstrap failed (log: $CACHE/debootstrap.log)" >&2; exit 1; }
  touch "$work/.base"
  log "debootstrap took $(( $(date +%s) - t0 )) s"
fi
log "installing $PACKAGES"
mount -t proc proc "$work/proc"
mount --bind /dev "$work/dev"
t1=$(date +%s)
chroot "$work" /usr/bin/env DEBIAN_FRONTEND=noninteractive bash -c \
  "apt-get update -qq && apt-get install -y -qq --no-install-recommends $PACKAGES" > "$CACHE/apt.log" 2>&1 \
  || { tail -20 "$CACHE/apt.log" >&2; echo "error: apt-get in the root failed (log: $CACHE/apt.log)" >&2; exit 1; }
chroot "$work" apt-get clean
log "packages took $(( $(date +%s) - t1 )) s; $(chroot "$work" blender --version 2>/dev/null | head -1)"
cleanup
rm -rf "$ROOTFS"
mv "$work" "$ROOTFS"
echo "$STAMP" > "$ROOTFS/.ready"
echo "$ROOTFS"
