# Set-up and the two everyday commands (see README.md):
#   make demo   build (release) and run the main job
#   make test   install what the tests need, then run them
# Both install the Debian packages below first, and only those that are missing.

SHELL := /bin/bash
CARGO ?= $(shell command -v cargo 2>/dev/null || echo $(HOME)/.cargo/bin/cargo)
# apt-get needs root; use sudo when not root.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

# petsc-dev brings Open MPI (mpicc, mpirun), hypre, MUMPS, ML and a Fortran/C toolchain;
# libclang-dev is for bindgen, pkg-config finds PETSc, povray renders the results.
DEB_PACKAGES := petsc-dev libclang-dev pkg-config povray

# The main job. (For now the PETSc self-check; the dam break replaces it.)
DEMO_ARGS := poisson --n 300 -ksp_type cg -pc_type hypre

.PHONY: all demo test deps lint clean

all: demo

demo: deps
	$(CARGO) build --release
	./target/release/mps $(DEMO_ARGS)

test: deps
	$(CARGO) test --release --workspace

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

# ---------------------------------------------------------------------------------------------
# Python venv (pyvista, for looking at results): the venv target goes HERE, and `test`/`demo`
# depend on it once there is something that needs it.
# ---------------------------------------------------------------------------------------------

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets --workspace -- -D warnings

clean:
	$(CARGO) clean
