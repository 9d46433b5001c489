#!/usr/bin/env bash
# The Python environment of tools/ray/kiln_ray.py: a venv in tools/ray/.venv (gitignored) with
# requirements.txt's pinned Ray, made once and remade when requirements.txt changes.
set -euo pipefail
cd "$(dirname "$0")"
python=${PYTHON:-python3}
stamp=.venv/requirements.txt
if [ -x .venv/bin/python ] && cmp -s requirements.txt "$stamp"; then
    exit 0
fi
echo "installing: Ray for tools/ray (pip, into tools/ray/.venv)"
rm -rf .venv
"$python" -m venv .venv
.venv/bin/pip install --quiet --disable-pip-version-check -r requirements.txt
cp requirements.txt "$stamp"
