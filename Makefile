# Every target creates and uses the project virtual environment on its own.
PYTHON   ?= python3
VENV     ?= .venv
PY       := $(VENV)/bin/python
STAMP    := $(VENV)/.installed
# every version make installs comes from the lock (pip-compile of pyproject.toml, `make lock`)
LOCK     := requirements.lock
PIP_PIN  := pip==26.3.1
LOCK_TOOL := pip-tools==7.7.0
LOCKVENV := .venv-lock
PROFILE  ?= quick
WORKERS  ?=
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: install test test-slow bench smoke perf lint lock clean

$(STAMP): pyproject.toml $(LOCK)
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet "$(PIP_PIN)"
	$(PY) -m pip install --quiet -c $(LOCK) -e ".[dev]"
	$(PY) -m benchmark.provenance --check-lock $(LOCK)
	@touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -n 2 --dist loadgroup

test-slow: $(STAMP)
	$(PY) -m pytest tests/slow -q

bench: $(STAMP)
	$(PY) -m benchmark bench --profile $(PROFILE) $(if $(WORKERS),--workers $(WORKERS),)

smoke: $(STAMP)
	$(PY) -m benchmark bench --profile smoke

perf: $(STAMP)
	$(PY) -m benchmark perf

lint: $(STAMP)
	$(VENV)/bin/ruff check .

# Regenerate the lock from pyproject.toml. Existing pins are kept; move them deliberately with
# `make lock UPGRADE=1` (everything) or `make lock UPGRADE_PACKAGE="mujoco numpy"` (see README).
lock:
	@test -x $(LOCKVENV)/bin/pip-compile || ($(PYTHON) -m venv $(LOCKVENV) && \
	  $(LOCKVENV)/bin/pip install --quiet "$(PIP_PIN)" "$(LOCK_TOOL)")
	CUSTOM_COMPILE_COMMAND="make lock" $(LOCKVENV)/bin/pip-compile --quiet --extra dev --strip-extras \
	  --allow-unsafe --no-emit-index-url --no-emit-find-links $(if $(UPGRADE),--upgrade,) \
	  $(foreach p,$(UPGRADE_PACKAGE),--upgrade-package $(p)) -o $(LOCK) pyproject.toml

clean:
	rm -rf $(VENV) $(LOCKVENV) runs
