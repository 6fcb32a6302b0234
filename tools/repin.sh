#!/usr/bin/env bash
# Resolve requirements.txt in a scratch venv and write the exact pins to constraints.txt.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scratch=$(mktemp -d)
python3.11 -m venv "$scratch/venv"
"$scratch/venv/bin/pip" install -q -r requirements.txt
"$scratch/venv/bin/python" tools/freeze_pins.py > constraints.txt
rm -rf "$scratch"
echo "constraints.txt rewritten; run make test"
