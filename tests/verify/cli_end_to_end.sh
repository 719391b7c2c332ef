#!/usr/bin/env bash
# dtmr bounds -> dtmr trusted -> dtmr certify -> dtmr-check / dtmr check (files and --run) ->
# dtmr certify --replay on a non-convex test scenario, and exit codes 1 and 2 on bad input.
# Usage: cli_end_to_end.sh DTMR DTMR_CHECK SOURCE_DIR WORK_DIR
set -u
dtmr=$1 check=$2 src=$3 work=$4
rm -rf "$work" && mkdir -p "$work" || exit 1
# The non-convex test scenario (12 pairs), with reference runs of 15 s to keep the test quick.
scenario=$work/scenario.yaml
sed 's/^duration: 60.0/duration: 15.0/' "$src/tests/proofs/data/nonconvex.yaml" > "$scenario"
fail() { echo "FAIL: $*" >&2; exit 1; }
"$dtmr" bounds --scenario "$scenario" --episodes 1 --out "$work/bounds.json" > /dev/null \
  || fail "dtmr bounds"
"$dtmr" trusted --scenario "$scenario" --bounds "$work/bounds.json" --out "$work/trusted.json" \
  > "$work/trusted.txt" || fail "dtmr trusted"
digest=$(sha256sum "$work/trusted.json" | cut -d' ' -f1)
grep -q "$digest" "$work/trusted.txt" || fail "dtmr trusted does not print the file's sha256"
"$dtmr" certify --scenario "$scenario" --bounds "$work/bounds.json" --stride 10 \
  --out "$work/cert" > /dev/null 2>&1 || fail "dtmr certify"
[ ! -e "$work/cert/trusted_inputs.json" ] || fail "certify wrote trusted inputs next to its output"
n=$(ls "$work"/cert/certificates/*.json | wc -l)
[ "$n" -gt 10 ] || fail "only $n certificates"
trust=(--trusted "$work/trusted.json" --bounds "$work/bounds.json")
"$check" "${trust[@]}" "$work"/cert/certificates/*.json > "$work/check.txt" \
  || fail "dtmr-check rejected a certificate"
grep -q "sha256 $digest" "$work/check.txt" || fail "dtmr-check does not print the trusted digest"
grep -q "certificates:.* safe;" "$work/check.txt" || fail "dtmr-check prints no counts"
"$check" "${trust[@]}" --run "$work/cert" > /dev/null || fail "dtmr-check --run"
"$dtmr" check "${trust[@]}" --run "$work/cert" > /dev/null || fail "dtmr check --run"
"$dtmr" check --scenario "$scenario" --bounds "$work/bounds.json" \
  "$work"/cert/certificates/*.json > /dev/null || fail "dtmr check --scenario rejected a certificate"
"$dtmr" certify --scenario "$scenario" --bounds "$work/bounds.json" --replay "$work/cert" \
  > /dev/null 2>&1 || fail "dtmr certify --replay"
# A model directory works as well as --bounds; the square footprint too.
mkdir -p "$work/model" && cp "$work/bounds.json" "$work/model/" || exit 1
"$dtmr" certify --scenario "$scenario" --model "$work/model" --stride 100 --footprint square \
  --out "$work/cert2" > /dev/null 2>&1 || fail "dtmr certify --model --footprint square"
# Bad input: exit 2 with a message naming the file; a tampered plan: exit 1 from --replay.
head -c 200 "$work/bounds.json" > "$work/truncated.json"
"$dtmr" certify --scenario "$scenario" --bounds "$work/truncated.json" --out "$work/bad" \
  2> "$work/err.txt"
[ $? -eq 2 ] || fail "truncated bounds: expected exit 2"
grep -q truncated.json "$work/err.txt" || fail "error does not name the file"
"$dtmr" certify --scenario "$scenario" --bounds "$work/bounds.json" --footprint disk \
  --out "$work/bad" 2> /dev/null
[ $? -eq 2 ] || fail "--footprint disk: expected exit 2"
first=$(ls "$work"/cert/certificates/*.json | head -1)
head -c 300 "$first" > "$work/truncated_cert.json"
"$dtmr" check "$work/truncated_cert.json" > /dev/null 2>&1
[ $? -eq 2 ] || fail "truncated certificate: expected exit 2"
sed 's/"robot_radius":"[^"]*"/"robot_radius":"1\/10"/' "$first" > "$work/shrunk.json"
"$dtmr" check --scenario "$scenario" --bounds "$work/bounds.json" "$work/shrunk.json" \
  > /dev/null 2>&1
[ $? -eq 1 ] || fail "shrunk radius: expected exit 1"
"$dtmr" check --scenario "$scenario" --trusted "$work/trusted.json" --bounds "$work/bounds.json" \
  "$first" > /dev/null 2>&1
[ $? -eq 2 ] || fail "--scenario with --trusted: expected exit 2"
"$check" --trusted "$work/trusted.json" "$first" > /dev/null 2>&1
[ $? -eq 2 ] || fail "--trusted without --bounds: expected exit 2"
cp -r "$work/cert" "$work/tampered"
sed -i 's/"prediction":\[\["\([-0-9]*\)/"prediction":[["\11/' "$work/tampered/certificates/$(basename "$first")"
"$dtmr" certify --scenario "$scenario" --bounds "$work/bounds.json" --replay "$work/tampered" \
  > /dev/null 2>&1
[ $? -eq 1 ] || fail "a tampered plan: expected exit 1 from --replay"
echo "cli end to end: $n certificates valid, the run whole and replayed; exit codes as documented"
