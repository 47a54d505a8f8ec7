# The two commands of the README: `make demo` and `make test`. Both build their own .venv.
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench evaluate clean venv

venv: $(STAMP)

# --system-site-packages lets Debian's rospy and tf2 (python3-rospy …) be seen when PYTHON=/usr/bin/python3.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv --system-site-packages $(VENV)
	$(VPY) -m pip install --quiet --upgrade pip
	$(VPY) -m pip install --quiet -e '.[dev,web]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/vborders demo --out out/demo

test: $(STAMP)
	$(VPY) -m ruff check src tests benchmarks
	$(VPY) -m mypy
	$(VPY) -m pytest -q

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(VPY) $$b || exit 1; done

evaluate: $(STAMP)
	$(VENV)/bin/vborders evaluate --full --out docs/evaluation

clean:
	rm -rf $(VENV) out
