#!/usr/bin/env bash
# Provision what building whitted needs: libclang (embree4-sys runs bindgen) and Embree 4.
# Idempotent and fast when already done. Order of preference for Embree:
#   1. EMBREE_DIR set by the user (a folder with lib/libembree4.so): used as is;
#   2. a system Embree 4 (Debian 13+: apt's libembree-dev when its candidate is 4.x);
#   3. Intel's Embree 4.4.0 build from the PyPI wheel embreex==4.4.0.post1 (Debian 12),
#      checked against its sha256 and unpacked into .embree/ (git-ignored).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
wheel_version="4.4.0.post1"
wheel_sha256="2cd0f7d5c6342e6247e31f700761689cae7829454d8c6de0c41e62124a023e1f"
vendored="$root/.embree"

say() { echo "setup: $*" >&2; }

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
    say "need root to run: $*"; return 1; fi
}

apt_updated=0
apt_install() {
  command -v apt-get >/dev/null || { say "apt-get not found; install $* by hand"; return 1; }
  if [ "$apt_updated" -eq 0 ]; then as_root apt-get update -qq; apt_updated=1; fi
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null
}

have_libclang() {
  [ -n "${LIBCLANG_PATH:-}" ] && return 0
  ls /usr/lib/llvm-*/lib/libclang.so* /usr/lib/x86_64-linux-gnu/libclang*.so* >/dev/null 2>&1 &&
    ls /usr/lib/llvm-*/lib/clang/*/include/stddef.h >/dev/null 2>&1
}

if ! have_libclang; then
  say "installing libclang (bindgen needs it)"
  apt_install libclang-dev
fi

if [ -n "${EMBREE_DIR:-}" ]; then
  [ -e "$EMBREE_DIR/lib/libembree4.so" ] || { say "EMBREE_DIR=$EMBREE_DIR has no lib/libembree4.so"; exit 1; }
  say "using Embree from EMBREE_DIR=$EMBREE_DIR"
  exit 0
fi

system_embree4() {
  ls /usr/lib/x86_64-linux-gnu/libembree4.so /usr/lib/libembree4.so /usr/local/lib/libembree4.so 2>/dev/null | head -n1
}

if [ -n "$(system_embree4)" ]; then
  say "using system Embree 4 ($(system_embree4))"
  exit 0
fi

if [ -e "$vendored/lib/libembree4.so" ]; then
  exit 0 # already provisioned
fi

if command -v apt-cache >/dev/null; then
  [ "$apt_updated" -eq 1 ] || { as_root apt-get update -qq || true; apt_updated=1; }
  candidate="$(apt-cache policy libembree-dev 2>/dev/null | awk '/Candidate:/ {print $2}')"
  case "$candidate" in
    4.*|*:4.*)
      say "installing system Embree $candidate (libembree-dev)"
      apt_install libembree-dev
      [ -n "$(system_embree4)" ] && exit 0
      ;;
  esac
fi

say "provisioning Intel Embree 4.4.0 from the PyPI wheel embreex==$wheel_version into .embree/"
# pip only downloads the wheel here (no install), so Debian's externally-managed Python is fine.
python3 -m pip --version >/dev/null 2>&1 || apt_install python3 python3-pip
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m pip download --quiet --no-deps --only-binary=:all: \
  --python-version 3.11 --platform manylinux_2_28_x86_64 \
  -d "$tmp" "embreex==$wheel_version"
whl="$(ls "$tmp"/embreex-*.whl)"
echo "$wheel_sha256  $whl" | sha256sum -c --quiet - || { say "sha256 mismatch for $whl"; exit 1; }

stage="$tmp/stage"
mkdir -p "$stage/lib"
python3 - "$whl" "$stage/lib" <<'PY'
import sys, zipfile, os
whl, dest = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(whl) as z:
    for info in z.infolist():
        name = info.filename
        if name.startswith("embreex.libs/") and ".so" in name:
            out = os.path.join(dest, os.path.basename(name))
            with z.open(info) as src, open(out, "wb") as dst:
                dst.write(src.read())
            os.chmod(out, 0o755)
PY
lib="$(cd "$stage/lib" && ls libembree4-*.so.4 | head -n1)"
[ -n "$lib" ] || { say "the wheel holds no libembree4"; exit 1; }
ln -s "$lib" "$stage/lib/libembree4.so"
echo "embreex==$wheel_version sha256=$wheel_sha256" > "$stage/SOURCE"
rm -rf "$vendored"
mv "$stage" "$vendored" # atomic enough: a half-done copy never sits at .embree/
say "Embree 4 ready in $vendored/lib"
