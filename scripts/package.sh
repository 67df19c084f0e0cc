#!/usr/bin/env bash
# Builds the npm package `veloframe` and packs it: target/npm/veloframe-<version>.tgz (version from
# Cargo.toml). Prints the size of each wasm module, raw and gzipped; fails when the estimator
# entry's module (wasm/: no simulator, no page classes) is over its budget of 250 kB gzipped.
source "$(dirname "$0")/lib.sh"
node_present

BUDGET_GZIP_BYTES=250000

build_package
out="$ROOT/target/npm"
say "npm pack"
(cd "$out/package" && npm pack --silent --pack-destination "$out" >/dev/null)
tgz="$out/veloframe-$(crate_version).tgz"
[ -f "$tgz" ] || die "npm pack did not write $tgz"

for name in wasm wasm-full; do
    wasm="$out/package/$name/veloframe_bg.wasm"
    printf '%-9s %s: %d bytes, %d bytes gzipped (gzip -9)\n' "$name" "$(basename "$wasm")" \
        "$(wc -c <"$wasm")" "$(gzip -9c "$wasm" | wc -c)"
done
printf 'package   %s: %d bytes\n' "$(basename "$tgz")" "$(wc -c <"$tgz")"
core_gzip="$(gzip -9c "$out/package/wasm/veloframe_bg.wasm" | wc -c)"
[ "$core_gzip" -le "$BUDGET_GZIP_BYTES" ] ||
    die "the estimator wasm is $core_gzip bytes gzipped, over the budget of $BUDGET_GZIP_BYTES"
