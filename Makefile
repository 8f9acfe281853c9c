# Two commands on a fresh machine: `make demo` (main job on the bundled data) and `make test`.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-fresh-env test-all bench golden clean clean-cache

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[all,test]"
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/sbg paper --quick --out out/paper

test: $(STAMP)
	$(PY) -m pytest -q -m "not slow" -n 2

# SBGMesh.fmu outside the test process: in a new virtual environment from its requirements.txt alone (fmpy,
# ecospy, libcosimpy, a C host), a fresh extraction that loads the bundled kernels instead of compiling
# them, 200 fresh host processes that exit normally, and valgrind's memcheck on a host's exit; the
# project's wheel installed into a fresh virtual environment and used from another folder
test-fresh-env: $(STAMP)
	$(PY) -m pytest -q -m slow -n 0 tests/fmu_build/test_fresh_env.py tests/fmu_build/test_kernels.py \
		tests/fmu_build/test_teardown.py tests/sbg/test_wheel.py

test-all: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) benchmarks/bench_sweep_point.py
	$(PY) benchmarks/bench_fmu.py
	$(PY) benchmarks/bench_sweeps.py --points 69

# regenerates tests/data/golden/gear_model.json (4x resolution); a commit that does so must say why
golden: $(STAMP)
	$(PY) tests/sbg_fmu/golden.py --write

# numba's cache only notices edits to a kernel's own file, not to kernels it inlines from others
clean-cache:
	find sbg_fmu sbg_fmi harness fmu_build -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-cache
	rm -rf $(VENV) out build *.egg-info
