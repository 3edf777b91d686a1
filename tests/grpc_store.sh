#!/usr/bin/env bash
# The store the gRPC tests serve (ctest fixture grpc_store): the demo
# models (isodex generate), an identical copy of one of them under another
# id (its most similar part), and a garbage file (a failed part), indexed
# with coarse sampling so that each model takes well under a second.
# Usage: grpc_store.sh ISODEX OUT_DIR
set -euo pipefail
isodex=$1
out=$2
rm -rf "$out"
mkdir -p "$out/models"
"$isodex" generate "$out/models" > /dev/null
cp "$out/models/freeform-c4.brep" "$out/models/freeform-c4-copy.brep"
printf 'ISO-10303-21;\nthis is not a model\n' > "$out/models/garbage.step"
"$isodex" index "$out/models" --db "$out/store.db" -j 2 \
  --target-points 400 --pairing-samples 150 --seed 7 > "$out/index.log" 2>&1
echo "grpc_store: $(grep -c . "$out/index.log") log lines; store at $out/store.db"
