#!/bin/sh
# Run the test suite under FreeCAD 1.0 (Debian 13, Python 3.13) in a chroot, against a checkout.
# Not part of CI: the lead runs it on the merged main.  Needs root (mount, chroot).
#
#   tools/test-freecad1.sh [CHECKOUT] [PYTEST ARGS...]     (CHECKOUT defaults to this one)
#
# The chroot (WIREWB_CHROOT, default /work/chroot-trixie) is made once, as
# /work/shared/FREECAD-NOTES.md describes:
#   debootstrap --variant=minbase trixie DIR <Debian mirror>; mount /proc /sys /dev /dev/pts;
#   chroot DIR apt-get install <the packages of tools/setup-debian.sh> ca-certificates;
#   copy the host's CA certificates to DIR/usr/local/share/ca-certificates/ and run
#   update-ca-certificates inside (pip needs them for .deps/).
# The checkout and the shared data (WIREWB_SHARED, default CHECKOUT/../shared) are bind-mounted
# side by side inside the chroot, so the tests find ../shared/data as on the host.
set -e
root="${WIREWB_CHROOT:-/work/chroot-trixie}"
here="$(cd "$(dirname "$0")/.." && pwd)"
if [ $# -gt 0 ] && [ -d "$1" ]; then checkout="$(cd "$1" && pwd)"; shift; else checkout="$here"; fi
shared="${WIREWB_SHARED:-$(dirname "$checkout")/shared}"
[ "$(id -u)" = 0 ] || { echo "test-freecad1: run as root (mount and chroot)" >&2; exit 2; }
[ -x "$root/usr/bin/freecadcmd" ] || { echo "test-freecad1: no FreeCAD in $root; make the chroot first (see this script's header)" >&2; exit 2; }

mounted=""
bind() {   # bind FROM at TO (inside the chroot) unless something is mounted there already
    mkdir -p "$2"
    if ! mountpoint -q "$2"; then mount --bind "$1" "$2"; mounted="$2 $mounted"; fi
}
cleanup() {   # rmdir only: it never removes anything a mount left behind
    for m in $mounted; do umount "$m" || umount -l "$m"; done
    rmdir "$run"/* "$run" 2>/dev/null || true
}
run="$root/work/run-$$"
trap cleanup EXIT INT TERM
for d in proc sys dev dev/pts; do bind "/$d" "$root/$d"; done
bind "$checkout" "$run/$(basename "$checkout")"
[ -d "$shared" ] && bind "$shared" "$run/shared" && mount -o remount,bind,ro "$run/shared"

chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 \
    PYTHONDONTWRITEBYTECODE=1 /bin/sh -c \
    'cd "$1" && shift && freecadcmd --version | head -1 && sh tools/setup-debian.sh &&
     /usr/bin/python3 -m pytest tests -q -p no:cacheprovider "$@"' \
    sh "/work/run-$$/$(basename "$checkout")" "$@"
