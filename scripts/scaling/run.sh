#!/usr/bin/env bash
# Per-stage 1 -> 2 thread scaling; see run.py and docs/performance.md.
#   scripts/scaling/run.sh [--rounds 5] [EXPERIMENT] [--set PATH=VALUE ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
TARGET=${CARGO_TARGET_DIR:-$PWD/target}
echo "== cargo build --release"
cargo build --release --quiet
exec python3 scripts/scaling/run.py --photonlab "$TARGET/release/photonlab" "$@"
