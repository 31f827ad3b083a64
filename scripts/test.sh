#!/usr/bin/env bash
# Run the test suite in the project's virtual environment: bash scripts/test.sh [pytest args].
#
# Sets up .venv first (fast when it is up to date).  pytest's exit code is passed through, and
# exit code 5 (no tests collected) counts as a failure.  `bash scripts/test.sh --foreign-nodes 3`
# runs the suite beside three foreign mount_analysis nodes on the domains its ROS tests would
# take first (test/conftest.py); the tests must avoid them.
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "${repo_root}/scripts/setup_venv.sh"
cd "${repo_root}"
rc=0
"${repo_root}/.venv/bin/python" -m pytest "$@" || rc=$?
if [[ "${rc}" -eq 5 ]]; then
    echo "test.sh: pytest collected no tests" >&2
fi
exit "${rc}"
