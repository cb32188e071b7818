#!/usr/bin/env bash
# The real-Blender scenario: Debian's Blender 4.3 with a window under Xvfb, the built zip installed
# into a fresh user folder, a user's session driven through the event loop (scenario.py), then the
# saved file reopened in a second Blender process (reopen.py). Needs root (chroot, mount).
#
#   bash tests/real_blender/run.sh ZIP OUT_DIR
#   EA_SOAK_SECONDS=600 bash tests/real_blender/run.sh ZIP OUT_DIR     (adds a 10-minute live soak)
#
# Writes OUT_DIR/report.json, OUT_DIR/reopen.json, screenshots and blender.log.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
PROJECT=$(cd "$HERE/../.." && pwd)
ZIP=$(realpath "$1"); OUT=$(realpath -m "$2")
VIDEOS=$(realpath "$PROJECT/../shared/data/video")
[ -f "$ZIP" ] || { echo "error: no zip at $ZIP" >&2; exit 1; }
[ -f "$VIDEOS/sad_to_happy_640x360.mp4" ] || { echo "error: ../shared/data/video is missing" >&2; exit 1; }

ROOTFS=$(bash "$PROJECT/scripts/real_blender/make_root.sh" | tail -1)
rm -rf "$OUT"; mkdir -p "$OUT"

# what the root sees: the zip and scripts (copied), the videos (read-only), the output folder
RUN=$ROOTFS/ea; mounts=()
cleanup() {
  for ((i=${#mounts[@]}-1; i>=0; i--)); do umount -R -l "${mounts[i]}" 2>/dev/null || true; done
}
trap cleanup EXIT
mkdir -p "$RUN"
for m in "$RUN" "$ROOTFS/proc" "$ROOTFS/dev"; do umount -R -l "$m" 2>/dev/null || true; done
rm -rf "${RUN:?}"/*
mkdir -p "$RUN/videos" "$RUN/out" "$RUN/user" "$RUN/tmp"
cp "$ZIP" "$HERE/scenario.py" "$HERE/reopen.py" "$RUN/"
mount -t proc proc "$ROOTFS/proc"; mounts+=("$ROOTFS/proc")
mount --rbind /dev "$ROOTFS/dev"; mounts+=("$ROOTFS/dev")
mount --bind -o ro "$VIDEOS" "$RUN/videos"; mounts+=("$RUN/videos")
mount --bind "$OUT" "$RUN/out"; mounts+=("$RUN/out")

in_root() {  # a clean environment: nothing of the host's Python or venv leaks in
  chroot "$ROOTFS" /usr/bin/env -i HOME=/ea/user PATH=/usr/bin:/bin LANG=C.UTF-8 TMPDIR=/ea/tmp \
    BLENDER_USER_RESOURCES=/ea/user EA_SOAK_SECONDS="${EA_SOAK_SECONDS:-0}" "$@"
}
zip_name=$(basename "$ZIP")
echo "== real Blender: $(in_root blender --version 2>/dev/null | head -1), window 1600x1000 under Xvfb"
t0=$(date +%s)
status=0
in_root timeout 1500 xvfb-run -a -s "-screen 0 1600x1000x24 -nolisten tcp" \
  blender -p 0 0 1600 1000 --python /ea/scenario.py -- "/ea/$zip_name" /ea/videos /ea/out \
  > "$OUT/blender.log" 2>&1 || status=$?
echo "== scenario: exit $status after $(( $(date +%s) - t0 )) s (log: $OUT/blender.log)"
if [ -f "$OUT/scene.blend" ]; then
  t1=$(date +%s)
  in_root timeout 300 blender --background /ea/out/scene.blend --python /ea/reopen.py -- /ea/out \
    > "$OUT/reopen.log" 2>&1 || echo "== reopen: exit $?"
  echo "== reopen took $(( $(date +%s) - t1 )) s"
fi
exit $status
