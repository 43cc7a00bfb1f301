#!/usr/bin/env bash
# The lock files: every package at one version, with the sha256 of every file of that version,
# resolved by uv (`uv pip compile --generate-hashes`) from loose inputs for the venv's Python, against
# the sources pip installs from: the index, plus the find-links and constraint files in pip's own
# configuration (here the folder holding the CPU build of torch).
#   requirements.lock        what make setup installs: requirements.txt, -llm, -rl and -ros2cli
#   requirements-bench.lock  the same, plus requirements-bench.txt (the benchmarks' other simulators),
#                            at requirements.lock's versions: pip install --require-hashes -r it
# Each lock records a digest of its inputs' requirement lines, so that setup can tell a lock older
# than its inputs.
#
#   scripts/lock.sh            regenerate both (make lock): the locked versions are kept wherever the
#                              inputs still allow them; packages the inputs add or drop are added or dropped
#   scripts/lock.sh --upgrade  regenerate at the newest versions the inputs allow (make lock UPGRADE=1)
#   scripts/lock.sh --check    exit 1, saying so, if a lock's inputs changed since it was made
set -eo pipefail
cd "$(dirname "$0")/.."
BASE=(requirements.txt requirements-llm.txt requirements-rl.txt requirements-ros2cli.txt)
declare -A INPUTS=([requirements.lock]="${BASE[*]}" [requirements-bench.lock]="${BASE[*]} requirements-bench.txt")
LOCKS=(requirements.lock requirements-bench.lock)   # in this order: the bench lock is constrained by the first

digest() {  # digest FILE...: their requirement lines (comments and blank lines left out), in file order
  local f
  for f in "$@"; do
    echo "== $f"
    sed -e 's/[[:space:]]*#.*$//' -e '/^[[:space:]]*$/d' "$f"
  done | sha1sum | cut -c1-12
}
recorded() { sed -n 's/^# inputs digest: \([0-9a-f]*\).*/\1/p' "$1" 2>/dev/null | head -1; }

case "${1:-}" in
  --check)
    for lock in "${LOCKS[@]}"; do
      # shellcheck disable=SC2086
      if [ ! -f "$lock" ]; then
        echo "$lock is missing: run make lock" >&2; exit 1
      elif [ "$(recorded "$lock")" != "$(digest ${INPUTS[$lock]})" ]; then
        echo "$lock is older than ${INPUTS[$lock]} (their requirement lines changed since it was made): run make lock" >&2
        exit 1
      fi
    done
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
  if grep -q '^uv==' requirements.lock 2>/dev/null; then
    pip install -q --require-hashes --no-deps -r <(awk '/^uv==/{p=1} p{print; if (!/\\$/) exit}' requirements.lock)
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

for lock in "${LOCKS[@]}"; do
  extra=()
  [ "$lock" = requirements.lock ] || extra=(--constraint requirements.lock)
  # shellcheck disable=SC2086
  uv pip compile --quiet --generate-hashes --python .venv/bin/python "${upgrade[@]}" "${sources[@]}" "${extra[@]}" \
    --custom-compile-command "make lock" --output-file "$lock" ${INPUTS[$lock]}
  # the digest line, third in the file, below uv's header
  # shellcheck disable=SC2086
  d=$(digest ${INPUTS[$lock]})
  sed -i '/^# inputs digest: /d' "$lock"
  sed -i "2a # inputs digest: $d (of the requirement lines of ${INPUTS[$lock]}; scripts/setup_env.sh refuses a lock whose inputs changed since)" "$lock"
  echo "$lock: $(grep -c '^[A-Za-z0-9]' "$lock") packages, inputs digest $d"
done
