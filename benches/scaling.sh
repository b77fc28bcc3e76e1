#!/usr/bin/env bash
# Time and peak memory of each strategy against trip length: the bundled Artemis Rural Road
# (1081 s) driven 1, 10 and 100 times back to back, one strategy per run of
# `emsopt run --json` (no --out: no time series kept), on the default scenario otherwise.
#   benches/scaling.sh [EMSOPT_BINARY] [REPEATS...]   (default: target/release/emsopt 1 10 100)
# Prints a Markdown table: wall time (s) and peak RSS (MB, /usr/bin/time's maximum resident
# set) per strategy and trip. OPTI2 and DP2 are measured up to 10x only unless asked:
# EMSOPT_SCALING_ALL=1 (DP2 on 100x takes about a quarter of an hour).
set -euo pipefail
cd "$(dirname "$0")/.."
emsopt="$(realpath "${1:-target/release/emsopt}")"
shift || true
repeats=("${@:-1 10 100}")
read -r -a repeats <<< "${repeats[*]}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (Debian package time)" >&2; exit 1; }
strategies=(BL1 OPTI1 RT1 DP1 BL2 OPTI2 RT2 DP2)
printf '| strategy |'; for r in "${repeats[@]}"; do printf ' %sx: s | %sx: MB |' "$r" "$r"; done; echo
printf '|---|'; for _ in "${repeats[@]}"; do printf -- '---:|---:|'; done; echo
for s in "${strategies[@]}"; do
  printf '| %s |' "$s"
  for r in "${repeats[@]}"; do
    if [ "$r" -gt 10 ] && { [ "$s" = OPTI2 ] || [ "$s" = DP2 ]; } && [ -z "${EMSOPT_SCALING_ALL:-}" ]; then
      printf ' – | – |'; continue
    fi
    cyc="$work/artemis_x$r.csv"
    if [ ! -f "$cyc" ]; then
      awk -F, -v n="$r" 'NR == 1 { print; next } { t[NR] = $1; v[NR] = $2; last = NR }
        END { span = t[last] + 1; for (k = 0; k < n; k++) for (i = 2; i <= last; i++) print t[i] + k * span "," v[i] }' \
        data/cycles/artemis_rural_road.csv > "$cyc"
    fi
    printf '[cycle]\nsource = "%s"\n[strategies]\nrun = ["%s"]\n' "$cyc" "$s" > "$work/s.toml"
    if out="$(/usr/bin/time -f '%e %M' "$emsopt" -q run "$work/s.toml" --json 2>&1 >/dev/null)"; then
      read -r secs kb <<< "$(tail -1 <<< "$out")"
      printf ' %.2f | %s |' "$secs" "$(awk -v k="$kb" 'BEGIN { printf "%.0f", k / 1024 }')"
    else
      printf ' failed | – |'
    fi
  done
  echo
done
