#!/usr/bin/env bash
# photonlab vs Mitsuba 3 at equal error, both renderers back to back (docs/vs_mitsuba.md).
#   scripts/vs_mitsuba/run.sh [run.py options: --scenes ring --spp 16 64 --no-cold --out DIR ...]
# From a clean clone: makes a venv with a pinned Mitsuba under target/ (gitignored),
# finds (or installs from Debian) a libLLVM that Dr.Jit's LLVM backend can use, builds
# photonlab in release mode, then runs run.py.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
TARGET=${CARGO_TARGET_DIR:-$ROOT/target}
VENV=$TARGET/mitsuba-venv
MITSUBA_VERSION=3.9.1   # the version that made refs/*_ref.exr (see their _meta.json)
NUMPY_VERSION=2.4.6
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null || PY=python3

if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import mitsuba, sys; sys.exit(mitsuba.__version__ != '$MITSUBA_VERSION')" 2>/dev/null; then
  echo "== venv $VENV: mitsuba==$MITSUBA_VERSION"
  "$PY" -m venv "$VENV"
  "$VENV/bin/pip" install --quiet "mitsuba==$MITSUBA_VERSION" "numpy==$NUMPY_VERSION"
fi

# Dr.Jit's LLVM backend loads libLLVM at run time. Debian 12's default LLVM (14/15)
# aborts on Mitsuba 3.9's kernels ("Cannot select ... fminimum"); LLVM 19 works.
find_llvm() {
  for f in "${DRJIT_LIBLLVM_PATH:-}" /usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 /usr/lib/x86_64-linux-gnu/libLLVM-19.so \
           /usr/lib/llvm-19/lib/libLLVM.so.19.1 /usr/lib/x86_64-linux-gnu/libLLVM.so.22.1 /usr/lib/llvm-22/lib/libLLVM.so.22.1; do
    if [ -n "$f" ] && [ -e "$f" ]; then echo "$f"; return 0; fi
  done
  return 1
}
if ! LLVM=$(find_llvm); then
  echo "== no libLLVM >= 19 found: installing Debian's libllvm19"
  if [ "$(id -u)" -ne 0 ]; then echo "error: need root (or set DRJIT_LIBLLVM_PATH to a libLLVM >= 19)" >&2; exit 1; fi
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libllvm19 >/dev/null
  LLVM=$(find_llvm) || { echo "error: libllvm19 installed but libLLVM not found" >&2; exit 1; }
fi
export DRJIT_LIBLLVM_PATH=$LLVM
# Smoke test of the llvm_ad_rgb variant (a 16x16 Cornell box from Mitsuba's own dict).
HOME_SMOKE=$(mktemp -d)
if ! HOME=$HOME_SMOKE "$VENV/bin/python" -c "
import mitsuba as mi
mi.set_variant('llvm_ad_rgb')
s = mi.cornell_box(); s['sensor']['film']['width'] = s['sensor']['film']['height'] = 16
mi.render(mi.load_dict(s), spp=1)" >/dev/null 2>&1; then
  rm -rf "$HOME_SMOKE"
  echo "error: Mitsuba's llvm_ad_rgb variant does not run with DRJIT_LIBLLVM_PATH=$LLVM" >&2; exit 1
fi
rm -rf "$HOME_SMOKE"
echo "== mitsuba $MITSUBA_VERSION llvm_ad_rgb with $LLVM"

echo "== cargo build --release"
cargo build --release --quiet
exec "$VENV/bin/python" "$ROOT/scripts/vs_mitsuba/run.py" --photonlab "$TARGET/release/photonlab" "$@"
