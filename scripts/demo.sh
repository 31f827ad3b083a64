#!/usr/bin/env bash
# Run the demo in the project's virtual environment: bash scripts/demo.sh [demo args].
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "${repo_root}/scripts/setup_venv.sh"
exec "${repo_root}/.venv/bin/python" -m mount_analysis.ros.demo "$@"
