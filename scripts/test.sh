#!/usr/bin/env bash
# Every test the project has, in the order CI runs them; `bash scripts/test.sh STAGE` runs one.
# Stages: fmt, clippy, doc, msrv, native, wasm, package, browser (no argument: all, in that order).
source "$(dirname "$0")/lib.sh"

STAGES=(fmt clippy doc msrv native wasm package browser)

# Test builds are built once: no incremental cache, and line tables instead of full debug info
# (backtraces keep their lines). Measured for the native stage alone: target/ 2.8 GB → 0.93 GB,
# the stage's time unchanged (6 min); a full run on a fresh clone: target/ 4.6 → 2.8 GB, 3.1 GB of
# free disk used in all. Either can be set back from the environment.
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
export CARGO_PROFILE_DEV_DEBUG="${CARGO_PROFILE_DEV_DEBUG:-line-tables-only}"

# A full run needs this much free disk where target/ lives (3.1 GB measured, above, and a margin).
NEEDED_GB=4

disk_report() {
    local free_gb
    free_gb=$(df -Pk "$ROOT" | awk 'NR == 2 { printf "%.1f", $4 / 1048576 }')
    say "free disk: $free_gb GB at $ROOT; target/ holds $(du -sh "$ROOT/target" 2>/dev/null | cut -f1 || echo nothing)"
    if awk -v f="$free_gb" -v n="$NEEDED_GB" 'BEGIN { exit !(f < n) }'; then
        printf 'warning: a full run writes about %s GB into target/; with %s GB free it may stop with "No space left on device"\n' \
            "$NEEDED_GB" "$free_gb" >&2
    fi
}

stage_fmt() {
    rust_components
    js_tools
    say "cargo fmt --check"
    cargo fmt --all -- --check
    say "prettier --check (www, www/tests, examples/embed, npm, scripts)"
    "$JS_BIN/prettier" --check "www/*.js" "www/tests/**/*.mjs" "examples/embed/*.{html,js,mjs,ts,json}" \
        "npm/*.{js,ts,json}" "scripts/*.mjs"
}

stage_clippy() {
    rust_components
    say "cargo clippy --all-targets -- -D warnings (and the library without the simulator)"
    cargo clippy -q --all-targets -- -D warnings
    cargo clippy -q --lib --no-default-features -- -D warnings
}

stage_doc() {
    say "cargo doc --no-deps (RUSTDOCFLAGS=-D warnings)"
    RUSTDOCFLAGS="-D warnings" cargo doc -q --no-deps --lib
}

stage_msrv() {
    msrv_toolchain
    say "cargo check --all-targets with rustc $MSRV (Cargo.toml rust-version)"
    CARGO_TARGET_DIR="$ROOT/target/msrv" "${MSRV_CARGO[@]}" check -q --all-targets
}

stage_native() {
    say "cargo test (native)"
    cargo test -q
}

stage_wasm() {
    node_present
    wasm_toolchain
    wasm_bindgen_cli
    say "wasm tests in Node (wasm-bindgen-test-runner): the dashboard, package and live bindings"
    CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner \
        "${WASM_CARGO[@]}" test --target wasm32-unknown-unknown --test wasm --test wasm_live
}

stage_package() {
    node_present
    bash scripts/package.sh
    package_consumer_test
}

stage_browser() {
    node_present
    chromium_present
    browser_test_deps
    build_wasm
    say "tsc --checkJs: the dashboard's JS against the package's generated .d.ts"
    "$JS_BIN/tsc" --noEmit -p www/tsconfig.json
    "$JS_BIN/tsc" --noEmit -p www/tsconfig.worker.json
    say "browser tests in headless Chromium (node --test, www/tests)"
    (cd www/tests && node --test --test-concurrency=1)
}

if [ $# -gt 1 ]; then die "usage: bash scripts/test.sh [STAGE]; stages: ${STAGES[*]}"; fi
if [ $# -eq 1 ]; then
    [[ " ${STAGES[*]} " == *" $1 "* ]] || die "unknown stage $1; stages: ${STAGES[*]}"
    "stage_$1"
else
    disk_report
    for stage in "${STAGES[@]}"; do
        started_s=$SECONDS
        "stage_$stage"
        say "stage $stage took $((SECONDS - started_s)) s"
    done
    disk_report
fi
