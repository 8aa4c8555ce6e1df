#!/usr/bin/env bash
# Installs the requirements of one optional extra of host/pyproject.toml (e.g. bench) into an existing .venv,
# without reinstalling the editable imuq package itself (so Python processes running in parallel keep working).
set -euo pipefail
venv=$1; extra=$2
[ -x "$venv/bin/python" ] || { echo "imuq: $venv missing (make venv first)" >&2; exit 1; }
list=$("$venv/bin/python" - "$extra" <<'PY'
import sys
try:
    import tomllib
except ImportError:  # Python < 3.11: the TOML parser pip vendors
    from pip._vendor import tomli as tomllib
with open("host/pyproject.toml", "rb") as fh:
    extras = tomllib.load(fh)["project"]["optional-dependencies"]
if sys.argv[1] not in extras:
    sys.exit(f"imuq: host/pyproject.toml has no extra {sys.argv[1]!r} (has: {', '.join(extras)})")
print("\n".join(extras[sys.argv[1]]))
PY
)
[ -n "$list" ] || exit 0
mapfile -t reqs <<<"$list"
echo "imuq: installing the $extra extra into .venv (pip): ${reqs[*]}"
"$venv/bin/python" -m pip install -q --disable-pip-version-check "${reqs[@]}" \
  || { echo "imuq: pip install failed (is PyPI reachable?)" >&2; exit 1; }
