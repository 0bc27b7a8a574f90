#!/usr/bin/env bash
# Bring your own data: a CSV with other column names and units, classified with a trained model.
#   usage: examples/byod/run.sh [DSGEN] [MODEL_JSON] [OUT_DIR]
# MODEL_JSON defaults to build/demo/model.json (made by `make demo`); it is trained if missing.
set -euo pipefail
DSGEN=${1:-dsgen}
MODEL=${2:-build/demo/model.json}
OUT=${3:-build/byod}
HERE=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$OUT"
[ -f "$MODEL" ] || "$DSGEN" train --out "$MODEL"

# 1. Map the file onto the canonical schema: names, units, sign convention, no target_valid column.
"$DSGEN" data validate "$HERE/my_trips.csv" \
    --column trip_id=Trip --column driver_id=Driver --column time_s=Timestamp_ms \
    --column speed_mps=VehicleSpeed_mph --column range_m=RadarRange_ft \
    --column range_rate_mps=RadarRangeRate_fps --column target_valid= \
    --units time=ms,speed=mph,range=ft,range_rate=ft/s --range-rate-sign -1 \
    --out "$OUT/trips.csv"

# 2. Steady car-following segments and their features.
"$DSGEN" features "$OUT/trips.csv" --out "$OUT/features.csv" --json "$OUT/features.json"

# 3. Driving style of every segment with the trained model (floating point).
"$DSGEN" classify "$MODEL" "$OUT/features.csv"
