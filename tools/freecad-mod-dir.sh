#!/bin/sh
# Print the Mod folder FreeCAD itself reads for this user ($HOME): getUserAppDataDir()/Mod.
# Debian's 0.20.2 and 1.0.0 read ~/.local/share/FreeCAD/Mod, builds keeping the old layout
# ~/.FreeCAD/Mod, 1.1 a versioned folder (~/.local/share/FreeCAD/v1-1/Mod): ask, do not guess.
set -e
out="$(freecadcmd -c "import os, FreeCAD; print('MODDIR=' + os.path.join(FreeCAD.getUserAppDataDir(), 'Mod'))" 2>&1)" ||
    { echo "freecad-mod-dir: freecadcmd failed: $out" >&2; exit 1; }
dir="$(printf '%s\n' "$out" | sed -n 's/^MODDIR=//p')"
[ -n "$dir" ] || { echo "freecad-mod-dir: FreeCAD printed no folder: $out" >&2; exit 1; }
printf '%s\n' "$dir"
