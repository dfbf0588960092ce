# SPH-DI: the two commands are `make demo` and `make test`; everything they need
# (venv, pinned packages, GoogleTest, the plugin build) is set up on the way.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
CPPBUILD := build/cpp
JOBS   ?= 2

PLUGIN_SOURCES := $(wildcard src/SPH-DI/*.cpp src/SPH-DI/*.h potentials/*) CMakeLists.txt cmake/SPHDILammps.cmake pyproject.toml
GTEST_CONFIG := /usr/lib/x86_64-linux-gnu/cmake/GTest/GTestConfig.cmake

.PHONY: all venv plugin demo test test-cpp test-python lint format validate bench clean distclean FORCE

all: plugin

# the venv, created once and reused; re-installed only when the pins change
$(VENV)/.deps: requirements.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	touch $@

venv: $(VENV)/.deps

# the plugin, built by scikit-build-core into the sphdi package (editable install);
# the install maps the package's files by name, so it is redone when the list of
# files changes (a module added, moved or removed), not when one is edited
PACKAGE_FILES := $(sort $(shell find python/sphdi -name '*.py' -o -name 'in.glass'))
$(VENV)/.package-files: FORCE | $(VENV)/.deps
	@echo '$(PACKAGE_FILES)' | cmp -s - $@ || echo '$(PACKAGE_FILES)' > $@

$(VENV)/.plugin: $(VENV)/.deps $(PLUGIN_SOURCES) $(VENV)/.package-files
	flock $(VENV)/.build.lock $(PY) -m pip install --quiet --no-build-isolation --no-deps -e .
	touch $@

plugin: $(VENV)/.plugin

$(GTEST_CONFIG):
	@echo "GoogleTest not found: installing Debian's googletest"
	(apt-get update -qq && apt-get install -y -qq googletest libgtest-dev) || \
	  (echo "could not install googletest; run: sudo apt-get install googletest libgtest-dev" && false)

$(CPPBUILD)/.built: $(VENV)/.deps $(GTEST_CONFIG) $(PLUGIN_SOURCES) $(wildcard unittest/cpp/*)
	mkdir -p $(CPPBUILD)
	cmake -S . -B $(CPPBUILD) -DPython3_EXECUTABLE=$(abspath $(PY)) -DSPHDI_ENABLE_TESTING=ON > $(CPPBUILD).configure.log || (cat $(CPPBUILD).configure.log && false)
	flock $(VENV)/.build.lock cmake --build $(CPPBUILD) -j $(JOBS)
	touch $@

test-cpp: $(CPPBUILD)/.built
	cd $(CPPBUILD) && ctest --output-on-failure

test-python: plugin
	$(PY) -m pytest unittest/python -q

# the Python package, its tests and the benchmarks against the rules of pyproject.toml
lint: venv
	$(VENV)/bin/ruff check python bench unittest/python

# LAMMPS' layout of the C++ sources (.clang-format); test_style.py checks it
format: venv
	$(VENV)/bin/clang-format -i src/SPH-DI/*.cpp src/SPH-DI/*.h unittest/cpp/*.cpp

test: test-cpp test-python

demo: plugin
	$(PY) -m sphdi demo --out out/demo

# full-size validation (long: the Evrard collapse alone takes ~40 min at 1e4 particles)
validate: plugin
	$(PY) -m sphdi validate all --out out/validation --publish doc/validation.md
	$(PY) -m sphdi.gravity evrard --n 10000 --t 3 --out out/gravity
	$(PY) -m sphdi extremes --out out/extremes
	$(PY) -m sphdi.timebins_study --n 40 --out out/timebins
	$(PY) -m sphdi.gravity evrard --n 10000 --t 0.8 --schemes ssph --integrator "" --out out/gravity_kdk
	$(PY) -m sphdi.gravity evrard --n 10000 --t 0.8 --schemes ssph --integrator "bins 8 limiter 2 forces active" --out out/gravity_bins
	$(PY) -m sphdi.gravity evrard --n 10000 --t 0.8 --schemes ssph --cfl 0.1 --integrator "bins 8 limiter 2 forces active" --out out/gravity_bins_cfl01
	$(PY) -m sphdi linear-growth --n 64 --out out/linear_growth
	$(PY) -m sphdi pancake --n 64 128 256 --out out/pancake --figure doc/figures/cosmology/pancake.png
	$(PY) -m sphdi pancake --n 64 128 256 --formulation disph --exponent 0.1 --out out/pancake_k0.1
	$(PY) -m sphdi pancake --n 64 128 256 --dark-matter --out out/pancake_dm
	$(PY) -m sphdi lcdm --n 64 --out out/lcdm64 --figures out/lcdm64/figures

bench: plugin
	$(PY) bench/run.py --out out/bench --publish doc/performance.md

clean:
	rm -rf build out

distclean: clean
	rm -rf $(VENV)
