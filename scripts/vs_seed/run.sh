#!/usr/bin/env bash
# The seed-comparison settings timed as whole processes (see run.py and docs/vs_seed.md).
#   scripts/vs_seed/run.sh [--runs 5] [--only ring_sppm_1,cornell_seed_settings] [--out DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
TARGET=${CARGO_TARGET_DIR:-$PWD/target}
echo "== cargo build --release"
cargo build --release --quiet
exec python3 scripts/vs_seed/run.py --photonlab "$TARGET/release/photonlab" "$@"
