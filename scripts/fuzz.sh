#!/usr/bin/env bash
# Runs every fuzz target of fuzz/ (cargo-fuzz, libFuzzer) for a bounded time each.
#
#   scripts/fuzz.sh              # CI: 7 s per target (about a minute in all, after the build)
#   scripts/fuzz.sh 600          # longer: 10 minutes per target
#   scripts/fuzz.sh 3600 records_xml   # one target for an hour
#
# The stable toolchain runs cargo-fuzz with RUSTC_BOOTSTRAP=1 (it needs -Z flags). Inputs that
# crash are written to fuzz/artifacts/<target>/; new interesting inputs go to a scratch corpus
# (fuzz/corpus-run/, ignored by git) so that the committed seed corpus fuzz/corpus/ stays small.
# libFuzzer's -malloc_limit_mb=300 makes any single allocation above 300 MB a failure.
# FUZZ_SANITIZER=none skips AddressSanitizer (a faster build; default: address).
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
SECONDS_EACH="${1:-7}"
shift || true
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
    TARGETS=(image_detect board_toml budget_toml calibration_json records_xml shard csv kuka_link)
fi
export RUSTC_BOOTSTRAP=1
if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked
fi
SAN="${FUZZ_SANITIZER:-address}"
cargo fuzz build --sanitizer "$SAN"
mkdir -p corpus-run
for t in "${TARGETS[@]}"; do
    mkdir -p "corpus-run/$t"
    cp -n "corpus/$t"/* "corpus-run/$t"/ 2>/dev/null || true
    printf '==> fuzz %s for %s s\n' "$t" "$SECONDS_EACH"
    log="corpus-run/$t.log"
    status=0
    cargo fuzz run --sanitizer "$SAN" "$t" "corpus-run/$t" -- \
        -max_total_time="$SECONDS_EACH" -malloc_limit_mb=300 -timeout=10 \
        -print_final_stats=1 >"$log" 2>&1 || status=$?
    grep -E 'stat::number_of_executed_units|Done [0-9]+ runs' "$log" || true
    # cargo fuzz exits non-zero on a crash, a timeout or an allocation over the limit.
    if [ "$status" -ne 0 ]; then
        tail -40 "$log" >&2
        echo "fuzz: target $t failed; the input is in fuzz/artifacts/$t/" >&2
        exit 1
    fi
done
echo "fuzz: all ${#TARGETS[@]} targets ran ${SECONDS_EACH} s each without a failure"
