# Set-up and the two everyday commands (see README.md):
#   make demo   build (release) and run the main job
#   make test   install what the tests need, then run them (profile `ci`)
#   make lint   cargo fmt --check, clippy and rustdoc with warnings as errors
# Both install the Debian packages below first, and only those that are missing.

SHELL := /bin/bash
CARGO ?= $(shell command -v cargo 2>/dev/null || echo $(HOME)/.cargo/bin/cargo)
# apt-get needs root; use sudo when not root.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

# petsc-dev brings Open MPI (mpicc, mpirun), hypre, MUMPS, ML and a Fortran/C toolchain;
# libclang-dev is for bindgen, pkg-config finds PETSc, povray renders the results;
# python3-venv, libgl1 and libxrender1 are for the test clients (pyvista and VTK's wheels);
# valgrind checks the PETSc layer's memory accesses (tests/memcheck.rs).
DEB_PACKAGES := petsc-dev libclang-dev pkg-config povray python3-venv libgl1 libxrender1 valgrind

# The main job: the paper's dam break end to end (run, free surface, POV-Ray renders at
# t = 0.25 s and 0.5 s). DEMO_PETSC holds the PETSc options of the run.
DEMO_OUT := out/dam_break_paper
DEMO_PETSC := -ksp_type cg -pc_type icc
MPS := ./target/release/mps

# The test clients (pyvista, VTK) live in a venv under the build folder.
VENV := target/venv
VENV_STAMP := $(VENV)/.installed

.PHONY: all demo test deps venv lint clean

all: demo

demo: deps
	$(CARGO) build --release
	$(MPS) run cases/dam_break_paper.toml --out $(DEMO_OUT) --overwrite $(DEMO_PETSC)
	$(MPS) surface $(DEMO_OUT) --times 0.25,0.5 --width 640 --height 480
	$(MPS) render $(DEMO_OUT) --times 0.25,0.5 --width 640 --height 480
	mkdir -p docs
	cp $(DEMO_OUT)/surface/surface_00025.png docs/dam_break_t0.25.png
	cp $(DEMO_OUT)/surface/surface_00050.png docs/dam_break_t0.50.png
	@echo "demo: results in $(DEMO_OUT); renders in docs/dam_break_t0.25.png and docs/dam_break_t0.50.png"

# The `ci` profile (Cargo.toml): optimised, with debug assertions and overflow checks.
test: deps venv
	MPS_REQUIRE_TOOLS=1 MPS_PYTHON=$(CURDIR)/$(VENV)/bin/python $(CARGO) test --profile ci --workspace

venv: $(VENV_STAMP)

# Rebuilt only when the pins change; quick otherwise.
$(VENV_STAMP): tests/python/requirements.txt
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
	touch $@

# Installs the Debian packages that are missing; quick (dpkg only) when all are there.
deps:
	@missing=""; \
	for p in $(DEB_PACKAGES); do \
	  dpkg -s "$$p" 2>/dev/null | grep -q '^Status: install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "make deps: installing$$missing"; \
	  $(SUDO) apt-get update && \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $$missing; \
	fi
	@[ -x "$(CARGO)" ] || { echo "make deps: cargo not found: install Rust >= 1.80 (https://rustup.rs)"; exit 1; }

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets --workspace -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps --workspace

clean:
	$(CARGO) clean
