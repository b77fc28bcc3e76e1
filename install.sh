#!/bin/sh
# Installs emsopt and the FMU library that `emsopt fmu build` packs:
#   PREFIX/bin/emsopt and PREFIX/lib/emsopt/libemsopt_fmu.so (and emsopt_fmu.dll for win64
#   when a mingw-w64 cross toolchain is installed)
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
# The same library for Windows, so that FMUs carry win64 too (Simulink, Dymola and AMESim
# seats): cross-built with the mingw-w64 toolchain when it and Rust's target are installed
# (Debian: apt install gcc-mingw-w64-x86-64; rustup target add x86_64-pc-windows-gnu).
if command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 \
  && rustup target list --installed 2>/dev/null | grep -qx x86_64-pc-windows-gnu; then
  CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=x86_64-w64-mingw32-gcc \
    cargo build --locked --release -p emsopt-fmu --target x86_64-pc-windows-gnu
  # Debug information and symbols off (16 MB -> 3.7 MB); the export table stays.
  x86_64-w64-mingw32-strip --strip-all -o "$PREFIX/lib/emsopt/emsopt_fmu.dll.tmp" \
    target/x86_64-pc-windows-gnu/release/emsopt_fmu.dll
  mv "$PREFIX/lib/emsopt/emsopt_fmu.dll.tmp" "$PREFIX/lib/emsopt/emsopt_fmu.dll"
  win64=" and emsopt_fmu.dll"
else
  win64=""
  echo "note: no mingw-w64 toolchain or x86_64-pc-windows-gnu target: FMUs will carry linux64 only" >&2
fi
mkdir -p "$PREFIX/share/doc/emsopt"
cp LICENSE-MIT LICENSE-APACHE THIRD_PARTY_NOTICES.md "$PREFIX/share/doc/emsopt/"
echo "installed $PREFIX/bin/emsopt, $PREFIX/lib/emsopt/libemsopt_fmu.so$win64 and $PREFIX/share/doc/emsopt/"
