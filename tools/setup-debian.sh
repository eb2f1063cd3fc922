#!/bin/sh
# Install what WireWorkbench needs on Debian or Ubuntu, only what is missing.
# Uses sudo when not root.  Python packages not in Debian go to .deps/ (pip --target).
set -e
here="$(cd "$(dirname "$0")/.." && pwd)"
packages="freecad python3-numpy python3-scipy python3-nlopt python3-serial python3-numba python3-pytest
python3-hypothesis python3-matplotlib python3-ezdxf python3-svgelements python3-pip python3-pypdf
xvfb xauth poppler-utils socat"
missing=""
for p in $packages; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
    echo "setup: installing$missing"
    sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo"
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q $missing
fi
if [ -s "$here/requirements-pypi.txt" ] && ! cmp -s "$here/requirements-pypi.txt" "$here/.deps/.installed" 2>/dev/null; then
    echo "setup: installing Python packages not in Debian into .deps/"
    rm -rf "$here/.deps"
    /usr/bin/python3 -m pip install -q --disable-pip-version-check --no-warn-script-location --root-user-action=ignore \
        --no-deps --target "$here/.deps" --upgrade -r "$here/requirements-pypi.txt"
    cp "$here/requirements-pypi.txt" "$here/.deps/.installed"
fi
