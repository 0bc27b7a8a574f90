#!/usr/bin/env bash
# A MATLAB .fis file to verified VHDL (every architecture) and C, the commands a user types.
#   usage: examples/matlab_fis/fis_to_hardware.sh FILE.fis [OUT_DIR] [DSGEN] [VECTORS]
# make test runs it on gbell_grid.fis, gauss_linear.fis, trap_rules.fis and trap_scattered.fis
# (tests/sim/test_matlab_fis_path.py).
set -euo pipefail
FIS=${1:?usage: fis_to_hardware.sh FILE.fis [OUT_DIR] [DSGEN] [VECTORS]}
OUT=${2:-build/$(basename "$FIS" .fis)}
DSGEN=${3:-dsgen}
VECTORS=${4:-2000}
mkdir -p "$OUT"
step() { printf '\n== %s\n' "$*"; }

step "1. import: the model, and fixed point against float at the default widths"
"$DSGEN" fis import "$FIS" --out "$OUT/model.json"

step "2. the quantized design (every width by range analysis) and its fidelity over every code"
"$DSGEN" spec "$OUT/model.json" --out "$OUT/spec.json"
"$DSGEN" fidelity "$OUT/model.json" --spec "$OUT/spec.json"

for ARCH in paper stream serial; do
  step "3. VHDL, --arch $ARCH: GHDL, every stage bit-exact on $VECTORS vectors, the AXI4-Lite bus"
  "$DSGEN" emit-vhdl "$OUT/model.json" --arch "$ARCH" --out "$OUT/vhdl_$ARCH"
  "$DSGEN" verify "$OUT/model.json" --vhdl "$OUT/vhdl_$ARCH" --vectors "$VECTORS" --no-fidelity
done

step "4. C: driver, bit-exact model, mock AXI (the application too for a driving-style model); gcc"
"$DSGEN" emit-c "$OUT/model.json" --spec "$OUT/spec.json" --out "$OUT/c"
"$DSGEN" verify "$OUT/model.json" --spec "$OUT/spec.json" --c "$OUT/c" --vectors "$VECTORS"

step "5. back to MATLAB: one .fis per network (a regressor's outputs: one .fis of several outputs), readable by readfis"
"$DSGEN" fis export "$OUT/model.json" --out "$OUT/fis"
printf '\n%s: verified VHDL (paper, stream, serial) and C in %s\n' "$FIS" "$OUT"
