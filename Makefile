# The README's two set-up commands. Both create .venv, install torch (the CPU build, pinned) and
# the project, then run the main job or the tests. Nothing else needs to be installed by hand.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.geoskill-installed

.PHONY: run test setup bench clean gl

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

# headless rendering for run-controller's video.mp4 (docs/design.md section 6); without them the run
# says why there is no video and goes on
GL_PACKAGES := libegl1 libegl-mesa0 libgl1-mesa-dri

gl:
	@dpkg -s $(GL_PACKAGES) >/dev/null 2>&1 || \
	  (apt-get update -qq && apt-get install -y -qq $(GL_PACKAGES) >/dev/null 2>&1) || \
	  echo "make: could not install $(GL_PACKAGES): the run will have no video"

run: $(STAMP) gl
	$(BIN)/run-controller

# the tests not marked `timing` or `realtime` on both cores, one test at a time to whichever
# worker is free (a test file whose module fixtures are costly, the recorded demos say, is one
# `xdist_group` kept on one worker; one BLAS/torch thread a worker), then the `timing` and
# `realtime` tests alone, so that no other test competes with their wall clock
test: $(STAMP)
	$(BIN)/ruff check .
	OMP_NUM_THREADS=1 $(BIN)/python -m pytest -q -m "not timing and not realtime" -n 2 --dist loadgroup
	$(BIN)/python -m pytest -q -m "timing or realtime"

bench: $(STAMP)
	$(BIN)/python bench/control_step.py --json control_step.json
	$(BIN)/python bench/train.py --skill grasp --json train_grasp.json
	$(BIN)/python bench/planner.py --json planner.json

clean:
	rm -rf $(VENV) runs .pytest_cache .ruff_cache
