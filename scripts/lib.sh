# shellcheck shell=bash
# Shared by the scripts in this folder: finds (and, once, installs) what the build needs.
# Every step checks first and does nothing when its tool is already there, so a second run is fast.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export PATH="$HOME/.cargo/bin:$PATH"

say() { printf '\033[1m== %s\033[0m\n' "$*" >&2; }
die() { printf 'error: %s\n' "$*" >&2; exit 1; }

apt_install() {
    command -v apt-get >/dev/null || die "need $* but this is not a Debian-like system; install them by hand"
    local sudo=""; [ "$(id -u)" = 0 ] || sudo="sudo"
    if [ ! -f /tmp/.veloframe-apt-updated ]; then
        $sudo apt-get update -qq >&2 && touch /tmp/.veloframe-apt-updated
    fi
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@" >&2
}

# The wasm32 toolchain. Sets WASM_CARGO (an array: the command that runs cargo for wasm32).
# 1. rustup with the wasm32 standard library already installed: the normal path on a laptop.
# 2. Debian's rustc-web with its library source, building std (-Zbuild-std): machines whose rustup
#    cannot download the wasm32 standard library.
# 3. otherwise try `rustup target add` (bounded: on a closed network it hangs), then 2 with apt.
wasm_toolchain() {
    local mode=""
    if command -v rustup >/dev/null && rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
        mode=rustup
    elif debian_web_toolchain_present; then
        mode=debian
    elif command -v rustup >/dev/null && timeout 60 rustup target add wasm32-unknown-unknown </dev/null >&2; then
        mode=rustup
    else
        say "rustup has no wasm32 standard library here: installing Debian's rustc-web toolchain"
        apt_install rustc-web cargo-web rust-web-src lld-19
        debian_web_toolchain_present || die "Debian's rustc-web toolchain did not install"
        mode=debian
    fi
    if [ "$mode" = rustup ]; then
        WASM_CARGO=(cargo)
    else
        WASM_CARGO=(env RUSTC_BOOTSTRAP=1 RUSTC=/usr/bin/rustc RUSTDOC=/usr/bin/rustdoc
            CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_LINKER=wasm-ld-19 CARGO_TARGET_DIR="$ROOT/target/wasm-debian"
            /usr/bin/cargo -Zbuild-std=std,panic_abort)
    fi
    WASM_TARGET_DIR="$ROOT/target"; [ "$mode" = rustup ] || WASM_TARGET_DIR="$ROOT/target/wasm-debian"
    export WASM_TARGET_DIR
}

debian_web_toolchain_present() {
    [ -x /usr/bin/cargo ] && [ -x /usr/bin/rustc ] && [ -d /usr/lib/rustlib/src/rust/library ] &&
        command -v wasm-ld-19 >/dev/null && /usr/bin/rustc --print target-list 2>/dev/null | grep -qx wasm32-unknown-unknown
}

# wasm-bindgen-cli at exactly the wasm-bindgen version that Cargo.lock pins.
wasm_bindgen_cli() {
    local want
    want="$(awk '/^name = "wasm-bindgen"$/{getline; gsub(/version = |"/,""); print; exit}' Cargo.lock)"
    [ -n "$want" ] || die "Cargo.lock has no wasm-bindgen entry"
    if ! wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $want"; then
        say "installing wasm-bindgen-cli $want (a few minutes, once)"
        cargo install -q wasm-bindgen-cli --version "$want" --force >&2
    fi
}

# rustfmt and clippy for the native toolchain.
rust_components() {
    if ! cargo fmt --version >/dev/null 2>&1 || ! cargo clippy --version >/dev/null 2>&1; then
        rustup component add rustfmt clippy >&2
    fi
}

# Node.js for the wasm tests and the static server.
node_present() {
    command -v node >/dev/null || apt_install nodejs npm
}

# The JavaScript tools (tsc, Prettier, binaryen's wasm-opt, Vite) in scripts/js, from its lockfile.
# Sets JS_BIN (their bin folder).
js_tools() {
    JS_BIN="$ROOT/scripts/js/node_modules/.bin"
    if [ ! -x "$JS_BIN/wasm-opt" ] || [ ! -x "$JS_BIN/tsc" ] || [ ! -x "$JS_BIN/prettier" ] || [ ! -x "$JS_BIN/vite" ]; then
        say "installing tsc, prettier, binaryen and vite for the scripts (npm, once)"
        (cd scripts/js && npm ci --no-audit --no-fund --loglevel=error >&2)
    fi
    export JS_BIN
}

# The version in Cargo.toml (the npm package's version too).
crate_version() {
    awk -F'"' '/^version = /{print $2; exit}' Cargo.toml
}

# Builds the npm package's files into target/npm/package (see scripts/package.sh): the wasm
# module twice, without the cargo features `sim` and `www` (wasm/, the estimator entry) and with
# them (wasm-full/, the `veloframe/full` entry the dashboard and the live page use), each through
# wasm-bindgen (with its .d.ts) and `wasm-opt -Oz` (npm's binaryen: Debian's version 108 cannot
# read today's rustc output, see docs/package.md), plus the entry files (index.js, node.js,
# full.js, full-node.js and their .d.ts, written by scripts/npm-entries.mjs from its one list of
# exports), npm/read-ride.js, the calibration JSON Schema and the licences.
build_package() {
    wasm_toolchain
    wasm_bindgen_cli
    js_tools
    local out="$ROOT/target/npm/package" features name
    rm -rf "$out"
    mkdir -p "$out"
    # The estimator entry is built for size (profile `wasm`, opt-level "z"), the full one (our
    # pages, a 1-hour ride in one go) for speed (profile `release`); docs/package.md has both.
    for name in wasm wasm-full; do
        local profile=wasm
        features=(--no-default-features)
        [ "$name" = wasm-full ] && features=() && profile=release
        say "building the wasm module ($name: profile $profile ${features[*]})"
        "${WASM_CARGO[@]}" build -q --lib --profile "$profile" --target wasm32-unknown-unknown "${features[@]}"
        wasm-bindgen --target web --out-dir "$out/$name" \
            "$WASM_TARGET_DIR/wasm32-unknown-unknown/$profile/veloframe.wasm"
        # The estimator entry also goes through binaryen's flatten + rereloop before -Oz and
        # drops the zero bytes of its data (wasm memory starts zeroed; Rust never uses the first
        # kilobyte): 3 kB less gzipped than -Oz alone (docs/package.md).
        local size_passes=()
        [ "$name" = wasm ] && size_passes=(--flatten --rereloop -Oz -Oz --zero-filled-memory --low-memory-unused)
        "$JS_BIN/wasm-opt" -Oz "${size_passes[@]}" --enable-bulk-memory --enable-nontrapping-float-to-int \
            --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue \
            "$out/$name/veloframe_bg.wasm" -o "$out/$name/veloframe_bg.wasm"
    done
    cp npm/*.js npm/README.md CHANGELOG.md "$out/"
    node scripts/npm-entries.mjs "$out"
    node -e '
        const fs = require("fs");
        const p = JSON.parse(fs.readFileSync("npm/package.json", "utf8"));
        p.version = process.argv[1];
        fs.writeFileSync(process.argv[2], JSON.stringify(p, null, 2) + "\n");
    ' "$(crate_version)" "$out/package.json"
    cargo run -q --release --features schema --example calibration_schema > "$out/calibration.schema.json"
    cp LICENSE-APACHE "$out/LICENSE-APACHE"
    cp LICENSE-MIT "$out/LICENSE-MIT"
}

# Builds the package and puts its files into www/pkg (what the dashboard and the live page import).
build_wasm() {
    build_package
    rm -rf www/pkg
    cp -r target/npm/package www/pkg
}

# Debian's Chromium for the browser tests (playwright-core drives it; no browser download).
chromium_present() {
    [ -x /usr/bin/chromium ] || apt_install chromium
}

# playwright-core (and the uPlot copy's source package) in www/tests, from its package-lock.
browser_test_deps() {
    if [ ! -f www/tests/node_modules/playwright-core/package.json ]; then
        say "installing playwright-core for the browser tests (npm, once)"
        (cd www/tests && { npm ci --no-audit --no-fund --loglevel=error >&2 || npm install --no-audit --no-fund --loglevel=error >&2; })
    fi
}

# A compiler of exactly Cargo.toml's rust-version for the MSRV check: rustup's toolchain of that
# version, or Debian's rustc-web when it is that version (on this machine Debian's is 1.96 and
# rustup has 1.95.0, so rust-version is 1.95). Sets MSRV and MSRV_CARGO (the command).
msrv_toolchain() {
    MSRV="$(awk -F'"' '/^rust-version = /{print $2; exit}' Cargo.toml)"
    local toolchain="$MSRV"; [[ "$MSRV" == *.*.* ]] || toolchain="$MSRV.0"
    if command -v rustup >/dev/null && rustup toolchain list | grep -q "^$toolchain-" &&
        rustup run "$toolchain" rustc --version | grep -q "^rustc $toolchain"; then
        MSRV_CARGO=(rustup run "$toolchain" cargo)
    elif [ -x /usr/bin/rustc ] && /usr/bin/rustc --version | grep -q "^rustc $MSRV"; then
        MSRV_CARGO=(env RUSTC=/usr/bin/rustc RUSTDOC=/usr/bin/rustdoc /usr/bin/cargo)
    else
        die "no rustc $MSRV (Cargo.toml rust-version) here: install it (rustup toolchain install $MSRV) or make rust-version true to a compiler this machine has"
    fi
    export MSRV
}

# The npm package as a user gets it (run after scripts/package.sh): installed from the tarball into
# an empty folder, examples/embed/estimate.mjs estimates a simulated ride in Node and must give the
# rotation `veloframe estimate --json` gives (to 1e-9); `tsc --noEmit` type-checks
# examples/embed/consumer.ts against the shipped .d.ts; Vite builds examples/embed/index.html, and
# that page, in headless Chromium, shows the CLI's status and angles for the dropped ride.
package_consumer_test() {
    js_tools
    local dir="$ROOT/target/npm/consumer" tgz
    tgz="$ROOT/target/npm/veloframe-$(crate_version).tgz"
    rm -rf "$dir"
    mkdir -p "$dir"
    cp examples/embed/index.html examples/embed/estimate.mjs examples/embed/consumer.ts \
        examples/embed/tsconfig.json "$dir/"
    say "npm install the packed package into an empty folder"
    (cd "$dir" && printf '{"name": "consumer", "private": true, "type": "module"}\n' >package.json &&
        npm install --no-audit --no-fund --loglevel=error "$tgz" >&2)
    say "Node: examples/embed/estimate.mjs gives the rotation of veloframe estimate --json"
    cargo run -q --release -- simulate --scenario commute_hills --seed 3 --duration 600 \
        --out "$dir/ride.csv"
    cargo run -q --release -- estimate "$dir/ride.csv" --json >"$dir/cli.json"
    (cd "$dir" && node estimate.mjs ride.csv >package-estimate.json)
    node scripts/same-rotation.mjs "$dir/cli.json" "$dir/package-estimate.json" 1e-9
    say "tsc --noEmit: examples/embed/consumer.ts against the shipped .d.ts"
    (cd "$dir" && "$JS_BIN/tsc" --noEmit -p tsconfig.json)
    say "Vite builds examples/embed/index.html from the installed package"
    "$JS_BIN/vite" build "$dir" --outDir "$dir/dist" --logLevel warn
    ls "$dir"/dist/assets/*.wasm >/dev/null 2>&1 || die "the Vite build has no wasm asset"
    say "Chromium: the built page estimates a dropped ride file like the CLI"
    chromium_present
    browser_test_deps
    node www/tests/embed-page.mjs "$dir/dist" "$dir/ride.csv" "$dir/cli.json"
}
