#!/usr/bin/env bash
# Creates .venv with everything the project needs (ROS 2 Jazzy wheels, colcon, torch CPU, extras)
# and builds the colcon workspace. Idempotent: a second run only rebuilds.
set -eo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
# shellcheck disable=SC1091
source .venv/bin/activate
stamp=.venv/.lgpf-deps-$(sha1sum requirements.txt | cut -c1-12)
if [ ! -f "$stamp" ]; then
  pip install -q --upgrade pip 'setuptools<80' wheel
  pip install -q torch==2.13.0
  pip install -q -r requirements.txt
  touch "$stamp"
fi
# The optional extra (local LLM, quality metrics): its own stamp, so editing it reinstalls only it.
llm_stamp=.venv/.lgpf-llm-deps-$(sha1sum requirements-llm.txt | cut -c1-12)
if [ ! -f "$llm_stamp" ]; then
  pip install -q -r requirements-llm.txt
  touch "$llm_stamp"
fi
# Headless Chromium for the live view's browser test (test/test_web_view.py skips, saying why, without it):
# Debian's package, installed where this runs as root with apt-get; elsewhere nothing is attempted.
if [ ! -x /usr/bin/chromium ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; } >/dev/null 2>&1 \
    || echo "setup_env.sh: apt-get could not install chromium; the browser test will be skipped" >&2
fi
# The RL extra (third-party trainers over the PettingZoo / Gymnasium interfaces): its own stamp too.
rl_stamp=.venv/.lgpf-rl-deps-$(sha1sum requirements-rl.txt | cut -c1-12)
if [ ! -f "$rl_stamp" ]; then
  pip install -q -r requirements-rl.txt torch==2.13.0
  touch "$rl_stamp"
fi
# The packages themselves, editable, so the lgpf-* commands are on PATH without the ROS CLI.
packages="src/lgpf_ros src/lgpf_pattern_synth src/lgpf_sim src/lgpf_policy src/lgpf_robot_bridge"
editable_stamp=.venv/.lgpf-editable-$(echo "$packages" | sha1sum | cut -c1-12)
if [ ! -f "$editable_stamp" ]; then
  # shellcheck disable=SC2086
  pip install -q --no-deps --no-build-isolation $(printf -- '-e %s ' $packages) >/dev/null 2>&1
  touch "$editable_stamp"
fi
# The ROS 2 CLI (ros2 launch/run/topic/param) where this workplace ships it beside the checkout: the
# tests of the README's ROS-host commands use it (test/test_ros_cli.py skips without it).
if [ -x ../shared/ros2cli/install.sh ] && [ ! -f .venv/opt/ros2cli/setup.bash ]; then
  ../shared/ros2cli/install.sh >/dev/null
fi
export AMENT_PREFIX_PATH="$VIRTUAL_ENV"
colcon build --symlink-install --event-handlers console_direct- >/dev/null 2>build.log || { cat build.log; exit 1; }
