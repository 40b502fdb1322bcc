#!/usr/bin/env bash
# Main job on a fresh machine: create .venv, install sdac_ros, then run the shipped
# Mini-Cheetah policy in simulation and print its evaluation table. Without a shipped
# policy, run a short SDAC training demo instead. Extra arguments go to sdac-eval.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${SDAC_VENV:-.venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q -e .
if [ -f policies/mini_cheetah.safetensors ]; then
  exec "$VENV/bin/sdac-eval" --robot mini_cheetah "$@"
fi
echo "no shipped policy: running a short training demo (sdac-train, 40k steps)"
exec "$VENV/bin/sdac-train" --robot mini_cheetah --run-dir runs/demo --total-steps 40000 \
  --eval-every 40000 --no-resume
