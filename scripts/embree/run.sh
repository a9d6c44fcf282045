#!/usr/bin/env bash
# photonlab's BVH against Embree on this machine (see run.py and docs/bvh.md, "Against Embree").
#   scripts/embree/run.sh [--rounds 3]
set -euo pipefail
cd "$(dirname "$0")/../.."
exec python3 scripts/embree/run.py "$@"
