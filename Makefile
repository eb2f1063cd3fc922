# WireWorkbench: `make demo` runs the built-in example end to end, `make test` the suite.
# Both install whatever is missing first (Debian packages, with sudo when not root).
PY := /usr/bin/python3
OUT ?= demo-output
# where `make install-mod` linked this folder before it asked FreeCAD (removed by uninstall-mod)
OLD_MODDIRS := $(HOME)/.local/share/FreeCAD/Mod $(HOME)/.FreeCAD/Mod

.PHONY: setup demo test bench install-mod uninstall-mod

setup:
	@sh tools/setup-debian.sh

demo: setup
	./wirewb demo --out $(OUT)

test: setup
	$(PY) -m pytest tests -q -p no:cacheprovider

bench: setup
	for b in bench/*.py; do PYTHONPATH=. $(PY) $$b || exit 1; done

# Link this folder into the Mod folder the installed FreeCAD reads (it says which:
# tools/freecad-mod-dir.sh); restart FreeCAD and pick "WireWorkbench".
install-mod:
	@d="$$(sh tools/freecad-mod-dir.sh)" && mkdir -p "$$d" && ln -sfn "$(CURDIR)" "$$d/WireWorkbench" && echo "linked $$d/WireWorkbench"

uninstall-mod:
	@for d in "$$(sh tools/freecad-mod-dir.sh)" $(OLD_MODDIRS); do [ -L "$$d/WireWorkbench" ] && rm "$$d/WireWorkbench" && echo "removed $$d/WireWorkbench"; done; true
