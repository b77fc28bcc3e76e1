#!/bin/sh
# Installs emsopt and the FMU library that `emsopt fmu build` packs:
#   PREFIX/bin/emsopt and PREFIX/lib/emsopt/libemsopt_fmu.so
# and the licences they carry: PREFIX/share/doc/emsopt/ (LICENSE-*, THIRD_PARTY_NOTICES.md)
# PREFIX defaults to cargo's install root ($CARGO_HOME, else ~/.cargo), whose bin/ is on the
# PATH after a rustup install. Usage: ./install.sh, or PREFIX=/opt/emsopt ./install.sh
set -eu
cd "$(dirname "$0")"
PREFIX="${PREFIX:-${CARGO_HOME:-$HOME/.cargo}}"
cargo install --locked --path . --root "$PREFIX"
cargo build --locked --release -p emsopt-fmu
mkdir -p "$PREFIX/lib/emsopt"
cp target/release/libemsopt_fmu.so "$PREFIX/lib/emsopt/libemsopt_fmu.so.tmp"
# Every FMU carries this library: without its debug information (18 MB -> 2.2 MB); its
# exported fmi2* functions stay.
if command -v strip >/dev/null 2>&1; then
  strip --strip-debug "$PREFIX/lib/emsopt/libemsopt_fmu.so.tmp"
else
  echo "note: strip not found: the FMU library keeps its debug information (about 18 MB)" >&2
fi
mv "$PREFIX/lib/emsopt/libemsopt_fmu.so.tmp" "$PREFIX/lib/emsopt/libemsopt_fmu.so"
mkdir -p "$PREFIX/share/doc/emsopt"
cp LICENSE-MIT LICENSE-APACHE THIRD_PARTY_NOTICES.md "$PREFIX/share/doc/emsopt/"
echo "installed $PREFIX/bin/emsopt, $PREFIX/lib/emsopt/libemsopt_fmu.so and $PREFIX/share/doc/emsopt/"
