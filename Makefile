# flexcreep entry points.  Every target goes through scripts/setup.sh (idempotent, ~1 s
# when nothing changed).  Extra CLI arguments: make run ARGS="run demos/X.toml --out out/x",
# extra pytest arguments: make test ARGS="-k beam".
SHELL := /bin/bash
.DEFAULT_GOAL := setup

VPY := .venv/bin/python
ARGS ?=

ifeq ($(shell id -u),0)
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
endif

.PHONY: setup run test bench docs clean distclean

setup:
	bash scripts/setup.sh

run:
	bash scripts/run.sh $(ARGS)

test:
	bash scripts/test.sh $(ARGS)

bench: setup
	$(VPY) -m flexcreep.cli bench $(ARGS)

docs: setup
	$(VPY) -m flexcreep.scene.docs > docs/scenes.md.tmp
	mv docs/scenes.md.tmp docs/scenes.md

clean:
	rm -rf out bench-out .pytest_cache docs/scenes.md.tmp

distclean: clean
	rm -rf .venv
