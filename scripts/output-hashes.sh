#!/usr/bin/env bash
# SHA-256 of every output the simulator writes: each built-in scenario's folder (metrics.json,
# CSV traces, PNG plots, run.mcap), the reproduction report (REPRODUCTION.md, docs/figures/*)
# and the fault campaign (faults.md, faults.csv, one folder per fault).
#
# Usage: scripts/output-hashes.sh [SIM_BINARY] [DEST]   (default: target/release/sim, out/hashes)
# Writes DEST/SHA256SUMS. Everything runs in one fixed scratch folder, so the paths the outputs
# name are the same on every call: two calls of the same build must give identical sums, and a
# refactoring that claims "outputs unchanged" is checked with `diff A/SHA256SUMS B/SHA256SUMS`.
set -euo pipefail
cd "$(dirname "$0")/.."
SIM=$(realpath "${1:-target/release/sim}")
DEST=${2:-out/hashes}
WORK=${TMPDIR:-/tmp}/irb6-output-hashes
rm -rf "$WORK"
mkdir -p "$WORK/runs" "$WORK/report/docs/figures"
for s in $("$SIM" list | awk '{print $1}'); do
  "$SIM" run "$s" --quiet --out "$WORK/runs/$s" >"$WORK/runs/$s.log" 2>&1
done
"$SIM" report --root "$WORK/report" >"$WORK/report.log" 2>&1
"$SIM" faults --out "$WORK/faults" >"$WORK/faults.log" 2>&1
(cd "$WORK" && find runs report faults -type f ! -name '*.log' | LC_ALL=C sort | xargs sha256sum >SHA256SUMS)
rm -rf "$DEST"
mkdir -p "$(dirname "$DEST")"
mv "$WORK" "$DEST"
echo "$(wc -l <"$DEST/SHA256SUMS") outputs hashed into $DEST/SHA256SUMS"
