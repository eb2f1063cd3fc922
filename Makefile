# WireWorkbench: `make demo` runs the built-in example end to end, `make test` the suite.
# Both install whatever is missing first (Debian packages, with sudo when not root).
PY := /usr/bin/python3
OUT ?= demo-output
MODDIRS := $(HOME)/.local/share/FreeCAD/Mod $(HOME)/.FreeCAD/Mod

.PHONY: setup demo test bench install-mod uninstall-mod

setup:
	@sh tools/setup-debian.sh

demo: setup
	./wirewb demo --out $(OUT)

test: setup
	$(PY) -m pytest tests -q -p no:cacheprovider

bench: setup
	for b in bench/*.py; do PYTHONPATH=. $(PY) $$b || exit 1; done

# Link this folder into the Mod directories of FreeCAD 0.20 (~/.FreeCAD/Mod) and 1.x
# (~/.local/share/FreeCAD/Mod); restart FreeCAD and pick "WireWorkbench".
install-mod:
	@for d in $(MODDIRS); do mkdir -p $$d && ln -sfn "$(CURDIR)" $$d/WireWorkbench && echo "linked $$d/WireWorkbench"; done

uninstall-mod:
	@for d in $(MODDIRS); do [ -L $$d/WireWorkbench ] && rm $$d/WireWorkbench && echo "removed $$d/WireWorkbench"; done; true
