#!/usr/bin/env bash
# The Kalthoff-Winkler deck at 2 mm, with and without micro-cracks, in both precisions of the fast
# pair and with the stock pair, on 1 and 2 ranks: the outputs a change that claims to keep every
# result the same must leave byte for byte the same.
#   bash tests/identity/kw2mm.sh PLUGIN.so OUTDIR      # run the cases into OUTDIR/<case>/
#   bash tests/identity/kw2mm.sh --compare A B         # cmp every output file of A with B
# Needs the host's env.sh sourced (lmp on PATH; tools/build.sh prints its path).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cases=(
  "ref-double-np1 1 -var pair peri/pmb/fast"
  "ref-double-np2 2 -var pair peri/pmb/fast"
  "ref-mixed-np2 2 -var pair peri/pmb/fast -var precision mixed"
  "ref-cache-np2 2 -var pair peri/pmb/fast -var pairpath cache"
  "mc-double-np2 2 -var pair peri/pmb/fast -var mc random -var area A1 -var seed 3"
  "mc-mixed-np2 2 -var pair peri/pmb/fast -var precision mixed -var mc random -var area A1 -var seed 3"
  "mc-stock-np2 2 -var pair peri/pmb -var mc random -var area A1 -var seed 3"
)
if [ "${1:-}" = --compare ]; then
  a=$2 b=$3 bad=0 n=0
  for c in "${cases[@]}"; do
    name=${c%% *}
    for f in $(cd "$a/$name" && ls | grep -v '^log'); do
      n=$((n + 1))
      cmp -s "$a/$name/$f" "$b/$name/$f" || { echo "differs: $name/$f"; bad=1; }
    done
  done
  [ "$bad" = 0 ] && echo "kw2mm: $n files identical"
  exit "$bad"
fi
plugin=$(realpath "$1") out=$2
mkdir -p "$out"
for c in "${cases[@]}"; do
  read -r name np args <<<"$c"
  mkdir -p "$out/$name"
  # shellcheck disable=SC2086
  mpirun --allow-run-as-root --oversubscribe -np "$np" lmp -in "$root/examples/kalthoff-winkler/kw.in" \
    -var dx 0.002 -var out "$out/$name" -var kwdir "$root/examples/kalthoff-winkler" -var plugin "$plugin" \
    $args -log "$out/$name/log.lammps" -screen none
  echo "kw2mm: $name done"
done
