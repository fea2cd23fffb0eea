#!/usr/bin/env bash
# Mutation testing of the verified core, the uncertainty engine and the calibration (issue 11;
# results and survivors in spec/mutants.md). Each mutant is one small change to the code (an
# operator, a constant, a function body); a mutant that no test catches is a test gap or an
# equivalent mutant. Long (hours on 2 cores for every mutant); not part of CI.
#
#   scripts/mutants.sh                      # every part, every mutant
#   scripts/mutants.sh core                 # one part: core | engine | calib | e2e | reflection
#   SHARD=0/6 scripts/mutants.sh engine     # a systematic sample: every 6th mutant
#
# Run it in a scratch worktree (`git worktree add ../mut HEAD`): it mutates the files in place
# (--in-place; cargo-mutants restores each file after its mutant) so that every mutant reuses
# the tree's build. Needs cargo-mutants (`cargo install cargo-mutants --locked`). Reports land
# in target/mutants/<part>/mutants.out/ (caught.txt, missed.txt, unviable.txt, timeout.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v cargo-mutants >/dev/null || cargo install cargo-mutants --locked
part=${1:-all}
mkdir -p target/mutants
shard=()
[ -n "${SHARD:-}" ] && shard=(--shard "$SHARD" --sharding round-robin)
# Options on the command line only (--no-config): Display and Debug text is not a result.
common=(--no-config --in-place --no-shuffle --timeout-multiplier 3 "${shard[@]}"
    -E 'impl .*Display' -E 'impl .*Debug' -E 'fmt\(')
# Integration and unit tests only: doctests are examples, not the audit's tests.
own_tests=(--cargo-test-arg=--lib --cargo-test-arg=--tests)

if [ "$part" = all ] || [ "$part" = core ]; then
    # The core, each mutant judged by the core's own tests (crates/drillvision-core/tests/).
    cargo mutants "${common[@]}" "${own_tests[@]}" -p drillvision-core --output target/mutants/core
fi
if [ "$part" = all ] || [ "$part" = engine ]; then
    # The engine, judged by its own tests.
    cargo mutants "${common[@]}" "${own_tests[@]}" -p drillvision-uncertainty \
        --output target/mutants/engine
fi
if [ "$part" = all ] || [ "$part" = calib ]; then
    # The calibration (root crate), judged by the calibration and measurement tests.
    cargo mutants "${common[@]}" -p drillvision -f 'src/calib/*.rs' --cargo-test-arg=--lib \
        --cargo-test-arg=--test=calib_board --cargo-test-arg=--test=calib_fit \
        --cargo-test-arg=--test=calib_image --cargo-test-arg=--test=calib_agrees_with_equations \
        --cargo-test-arg=--test=calib_cli --cargo-test-arg=--test=measure_iterative \
        --cargo-test-arg=--test=measure_cell \
        --cargo-test-arg=--test=board_parameters_from_a_pinhole_render \
        --output target/mutants/calib
fi
if [ "$part" = all ] || [ "$part" = e2e ]; then
    # Eqs. (3) and (8) must also fail an end-to-end test of the application: calibrate from a
    # rendered board image, then measure rendered holes (tests/calib_cli.rs, measure_cell.rs).
    cargo mutants "${common[@]}" -p drillvision-core -f eq03_weak_perspective.rs -f eq08_hand_eye.rs \
        --test-package drillvision --cargo-test-arg=--test=calib_cli \
        --cargo-test-arg=--test=measure_cell --output target/mutants/e2e
fi
if [ "$part" = all ] || [ "$part" = reflection ]; then
    # The detector's two-step edge beside a reflection (issue 14), judged by its unit tests
    # and the stage tests (tests/detect_stages.rs: where the pass's test fires).
    cargo mutants "${common[@]}" -p drillvision -f src/detect/reflection.rs \
        --cargo-test-arg=--lib --cargo-test-arg=--test=detect_stages \
        --output target/mutants/reflection
fi
for d in target/mutants/*/mutants.out; do
    [ -d "$d" ] || continue
    c=$(wc -l < "$d/caught.txt"); m=$(wc -l < "$d/missed.txt")
    t=$(wc -l < "$d/timeout.txt" 2>/dev/null || echo 0); u=$(wc -l < "$d/unviable.txt")
    echo "$d: caught $c, missed $m, timeout $t, unviable $u; caught/(viable) = $(awk -v c="$c" -v m="$m" -v t="$t" 'BEGIN { v = c + m + t; printf "%.1f %%", v ? 100 * (c + t) / v : 0 }')"
done
