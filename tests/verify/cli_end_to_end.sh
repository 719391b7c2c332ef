#!/usr/bin/env bash
# dtmr bounds -> dtmr certify -> dtmr check / dtmr-check on the shipped scenario, and exit 2 on bad
# input. Usage: cli_end_to_end.sh DTMR DTMR_CHECK SOURCE_DIR WORK_DIR
set -u
dtmr=$1 check=$2 src=$3 work=$4
rm -rf "$work" && mkdir -p "$work" || exit 1
fail() { echo "FAIL: $*" >&2; exit 1; }
"$dtmr" bounds --scenario "$src/scenarios/paper_sim.yaml" --episodes 2 --out "$work/bounds.json" \
  || fail "dtmr bounds"
"$dtmr" certify --scenario "$src/scenarios/paper_sim.yaml" --bounds "$work/bounds.json" \
  --stride 25 --out "$work/cert" || fail "dtmr certify"
n=$(ls "$work"/cert/certificates/*.json | wc -l)
[ "$n" -gt 10 ] || fail "only $n certificates"
"$check" --trusted "$work/cert/trusted_inputs.json" --bounds "$work/bounds.json" \
  "$work"/cert/certificates/*.json || fail "dtmr-check rejected a certificate"
"$dtmr" check --scenario "$src/scenarios/paper_sim.yaml" --bounds "$work/bounds.json" \
  "$work"/cert/certificates/*.json || fail "dtmr check rejected a certificate"
# A model directory works as well as --bounds.
mkdir -p "$work/model" && cp "$work/bounds.json" "$work/model/" || exit 1
"$dtmr" certify --scenario "$src/scenarios/paper_sim.yaml" --model "$work/model" --stride 100 \
  --out "$work/cert2" > /dev/null || fail "dtmr certify --model"
# Bad input: exit 2 with a message naming the file.
head -c 200 "$work/bounds.json" > "$work/truncated.json"
"$dtmr" certify --scenario "$src/scenarios/paper_sim.yaml" --bounds "$work/truncated.json" \
  --out "$work/bad" 2> "$work/err.txt"
[ $? -eq 2 ] || fail "truncated bounds: expected exit 2"
grep -q truncated.json "$work/err.txt" || fail "error does not name the file"
first=$(ls "$work"/cert/certificates/*.json | head -1)
head -c 300 "$first" > "$work/truncated_cert.json"
"$dtmr" check "$work/truncated_cert.json" 2> /dev/null
[ $? -eq 2 ] || fail "truncated certificate: expected exit 2"
sed 's/"robot_radius":"[^"]*"/"robot_radius":"1\/10"/' "$first" > "$work/shrunk.json"
"$dtmr" check --scenario "$src/scenarios/paper_sim.yaml" "$work/shrunk.json" 2> /dev/null
[ $? -eq 1 ] || fail "shrunk radius: expected exit 1"
echo "cli end to end: $n certificates valid; bad input exit codes as documented"
