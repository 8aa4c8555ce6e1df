#!/usr/bin/env bash
# Creates the local .venv and installs the host package (editable) with its test/bench extras.
set -euo pipefail
venv=$1; py=${2:-python3}
if [ ! -x "$venv/bin/python" ]; then
  echo "imuq: creating $venv"
  "$py" -m venv "$venv" || { echo "imuq: '$py -m venv' failed: install python3-venv (apt-get install python3-venv)" >&2; exit 1; }
fi
echo "imuq: installing the host package into .venv (pip) ..."
"$venv/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip >/dev/null || true
"$venv/bin/python" -m pip install -q --disable-pip-version-check -e "host[dev]" \
  || { echo "imuq: pip install failed (is PyPI reachable?)" >&2; exit 1; }
