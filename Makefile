# The two commands of the README: `make demo` and `make test`. Both set everything up first.
SHELL := /bin/bash
VENV := .venv
ROBOTS ?= 20
PROMPT ?= the letter R, then a heart

.PHONY: setup lock demo test test-fast clean

setup:   # .venv at the versions in requirements.lock (hash-checked), the workspace built
	./scripts/setup_env.sh

lock:    # requirements.lock from requirements*.txt, locked versions kept; UPGRADE=1: the newest they allow
	./scripts/lock.sh $(if $(UPGRADE),--upgrade)

demo: setup
	source $(VENV)/bin/activate && source scripts/ros_env.sh && \
	  lgpf-up --robots $(ROBOTS) --prompt "$(PROMPT)" --timeout 240 --formed-at 1.0 --metrics-json out/demo_metrics.json --record out/demo.gif

test: setup
	source $(VENV)/bin/activate && source scripts/ros_env.sh && export ROS_PYTHON_CHECK_FIELDS=1 && \
	  python -m pytest test -q -p no:cacheprovider

test-fast: setup   # the suite without the real-ROS-CLI group (test/test_ros_cli.py, marker ros_cli)
	source $(VENV)/bin/activate && source scripts/ros_env.sh && export ROS_PYTHON_CHECK_FIELDS=1 && \
	  python -m pytest test -q -p no:cacheprovider -m "not ros_cli"

clean:
	rm -rf build install log out
