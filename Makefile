# The two set-up commands (README): `make demo` and `make test`.
PYTHON ?= python3

.PHONY: demo test install avatars bench gallery

install:
	$(PYTHON) -m pip install --quiet --disable-pip-version-check -e .

# Installs the package and compiles the walk onto the default avatar.
demo: install
	mkdir -p out
	step2vrml gallery/body/walk.step default -o out/walk.wrl
	step2vrml gallery/body/walk.step default -o out/walk.x3d
	@echo "wrote out/walk.wrl and out/walk.x3d"

# Installs everything the tests need (pip extras, npm players, chromium) and runs them.
test:
	bash tools/install-test-deps.sh
	$(PYTHON) -m pytest -q

avatars: install
	$(PYTHON) hanim_models/generate.py

bench: install
	for b in bench/*.py; do $(PYTHON) $$b || exit 1; done

gallery: install
	step2vrml gallery gallery -o site
