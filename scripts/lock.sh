#!/usr/bin/env bash
# requirements.lock: every package that make setup installs into .venv, one version each, with the
# sha256 of every file of that version, resolved by uv (`uv pip compile --generate-hashes`) from the
# loose inputs below for the venv's Python, against the sources pip installs from: the index, plus
# the find-links and constraint files in pip's own configuration (here the folder holding the CPU
# build of torch). The lock records a digest of its inputs' requirement lines, so that setup can tell
# a lock older than its inputs.
#
#   scripts/lock.sh            regenerate (make lock): the locked versions are kept wherever the inputs
#                              still allow them; packages the inputs add or drop are added or dropped
#   scripts/lock.sh --upgrade  regenerate at the newest versions the inputs allow (make lock UPGRADE=1)
#   scripts/lock.sh --check    exit 1, saying so, if the inputs changed since the lock was made
set -eo pipefail
cd "$(dirname "$0")/.."
INPUTS=(requirements.txt requirements-llm.txt requirements-rl.txt requirements-ros2cli.txt)
LOCK=requirements.lock

digest() {  # the inputs' requirement lines (comments and blank lines left out), in file order
  local f
  for f in "${INPUTS[@]}"; do
    echo "== $f"
    sed -e 's/[[:space:]]*#.*$//' -e '/^[[:space:]]*$/d' "$f"
  done | sha1sum | cut -c1-12
}
recorded() { sed -n 's/^# inputs digest: \([0-9a-f]*\).*/\1/p' "$LOCK" 2>/dev/null | head -1; }

case "${1:-}" in
  --check)
    [ -f "$LOCK" ] || { echo "$LOCK is missing: run make lock" >&2; exit 1; }
    if [ "$(recorded)" != "$(digest)" ]; then
      echo "$LOCK is older than ${INPUTS[*]} (their requirement lines changed since it was made): run make lock" >&2
      exit 1
    fi
    exit 0 ;;
  --upgrade) upgrade=(--upgrade) ;;
  "") upgrade=() ;;
  *) echo "usage: scripts/lock.sh [--upgrade | --check]" >&2; exit 2 ;;
esac

PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
# shellcheck disable=SC1091
source .venv/bin/activate
# uv itself at the lock's version, checked by its hash (it is in the lock: requirements.txt names it)
if ! command -v uv >/dev/null || [ "$(dirname "$(command -v uv)")" != "$VIRTUAL_ENV/bin" ]; then
  if grep -q '^uv==' "$LOCK" 2>/dev/null; then
    pip install -q --require-hashes --no-deps -r <(awk '/^uv==/{p=1} p{print; if (!/\\$/) exit}' "$LOCK")
  else
    pip install -q uv
  fi
fi

# pip's configured sources beside the index (pip config list: key='value value ...'; PIP_* variables included)
sources=()
while IFS= read -r line; do
  key=${line%%=*}; value=${line#*=}; value=${value#\'}; value=${value%\'}
  for v in $value; do
    case "$key" in
      *.find-links) option=--find-links ;;
      *.constraint) option=--constraint ;;
      *) continue ;;
    esac
    [[ " ${sources[*]} " == *" $option $v "* ]] || sources+=("$option" "$v")
  done
done < <(pip config list 2>/dev/null)

uv pip compile --quiet --generate-hashes --python .venv/bin/python "${upgrade[@]}" "${sources[@]}" \
  --custom-compile-command "make lock" --output-file "$LOCK" "${INPUTS[@]}"
# the digest line, second in the file, below uv's header
d=$(digest)
sed -i '/^# inputs digest: /d' "$LOCK"
sed -i "2a # inputs digest: $d (of the requirement lines of ${INPUTS[*]}; scripts/setup_env.sh refuses a lock whose inputs changed since)" "$LOCK"
echo "$LOCK: $(grep -c '^[A-Za-z0-9]' "$LOCK") packages, inputs digest $d"
