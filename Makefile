# The two commands of the README: `make demo` and `make test`. Both build their own venvs.
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# ROS 2 (the ros-kilted-* wheels from PyPI) in a venv of its own, without system site packages:
# the wheels' std_msgs, nav_msgs … would shadow Debian's ROS 1 packages of the same names.
# The wheels are built for CPython 3.10-3.13 (manylinux_2_28): $(PYTHON) when it is one of
# those (Debian 12's /usr/bin/python3 is 3.11), else the first such python on PATH.
VENV2 := .venv-ros2
VPY2 := $(VENV2)/bin/python
STAMP2 := $(VENV2)/.installed
PYTHON2 ?= $(shell for p in $(PYTHON) python3.12 python3.11 python3.10 python3.13; do \
  if command -v $$p >/dev/null 2>&1 && $$p -c 'import sys; sys.exit(not (3, 10) <= sys.version_info[:2] <= (3, 13))' 2>/dev/null; \
  then echo $$p; break; fi; done)
# What the wheels need at run time (a sourced ROS 2 sets these itself).
ROS2_ENV = LD_LIBRARY_PATH=$(abspath $(VENV2))/lib AMENT_PREFIX_PATH=$(abspath $(VENV2))

.PHONY: demo test lint bench evaluate clean venv venv-ros2

venv: $(STAMP)

venv-ros2: $(STAMP2)

# --system-site-packages lets Debian's rospy and tf2 (python3-rospy …) be seen when PYTHON=/usr/bin/python3.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv --system-site-packages $(VENV)
	$(VPY) -m pip install --quiet --upgrade pip
	$(VPY) -m pip install --quiet -e '.[dev,web]'
	touch $(STAMP)

$(STAMP2): pyproject.toml
	@test -n "$(PYTHON2)" || { echo "error: no Python 3.10-3.13 for the ROS 2 wheels: set PYTHON2=..." >&2; exit 2; }
	$(PYTHON2) -m venv $(VENV2)
	$(VPY2) -m pip install --quiet --upgrade pip
	$(VPY2) -m pip install --quiet -e '.[dev,ros2]'
	touch $(STAMP2)

demo: $(STAMP)
	$(VENV)/bin/vborders demo --out out/demo

# ROS 1 tests in .venv, ROS 2 tests in .venv-ros2: never both middlewares' packages in one process.
test: $(STAMP) $(STAMP2)
	$(VPY) -m ruff check src tests benchmarks
	$(VPY) -m mypy
	$(VPY) -m pytest -q --ignore=tests/ros2
	$(ROS2_ENV) $(VPY2) -m pytest -q tests/ros2

bench: $(STAMP) $(STAMP2)
	for b in benchmarks/bench_*.py; do case $$b in *bench_ros2.py) ;; *) $(VPY) $$b || exit 1;; esac; done
	$(ROS2_ENV) $(VPY2) benchmarks/bench_ros2.py

evaluate: $(STAMP)
	$(VENV)/bin/vborders evaluate --full --out docs/evaluation

clean:
	rm -rf $(VENV) $(VENV2) out
