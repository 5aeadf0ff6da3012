# Every target creates and uses the project virtual environment on its own.
PYTHON   ?= python3
VENV     ?= .venv
PY       := $(VENV)/bin/python
STAMP    := $(VENV)/.installed
PROFILE  ?= quick
WORKERS  ?=
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: install test test-slow bench smoke perf lint clean

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[dev]"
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

clean:
	rm -rf $(VENV) runs
