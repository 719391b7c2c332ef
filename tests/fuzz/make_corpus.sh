#!/usr/bin/env bash
# Builds the fuzz test's base inputs with dtmr itself (deterministic: fixed seeds):
#   OUT/tiny.yaml, OUT/model/{tree.json,samples.csv,bounds.json,manifest.json,calibration.json,...},
#   OUT/cert/{trusted_inputs.json,bounds.json,certificates/*.json}, OUT/queries.csv
# usage: make_corpus.sh DTMR_EXE OUT_DIR
set -euo pipefail
dtmr=$1
out=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
rm -rf "$out"
mkdir -p "$out"
cp "$here/data/tiny.yaml" "$out/tiny.yaml"
"$dtmr" train --quiet --scenario "$out/tiny.yaml" --episodes 2 --seed 1 --bounds max --out "$out/model" >/dev/null
"$dtmr" certify --quiet --scenario "$out/tiny.yaml" --model "$out/model" --out "$out/cert" \
  --stride 10 >/dev/null
# The trusted inputs, as a person would generate and review them apart from the certificates.
"$dtmr" trusted --scenario "$out/tiny.yaml" --bounds "$out/cert/bounds.json" \
  --out "$out/cert/trusted_inputs.json" >/dev/null
# Queries: the first rows of the training samples without the label.
head -n 40 "$out/model/samples.csv" | cut -d, -f1-4 >"$out/queries.csv"
ls "$out/cert/certificates" | head -n 1 >/dev/null
