#!/usr/bin/env bash
# Cross-configuration determinism audit: the golden-digest test in every build configuration this
# machine can reach, the in-process `grains audit`, and bounded fuzz runs. Prints one table; exits
# non-zero if any row that ran failed. Rows whose toolchain is missing print
# "skipped: target unavailable" and never fail the run.
#   scripts/cross-audit.sh [FUZZ_SECONDS]      (default 60 per fuzz target)
set -uo pipefail
cd "$(dirname "$0")/.."
fuzz_s=${1:-60}
export INSTA_UPDATE=no CARGO_TERM_COLOR=never
rows=()
failed=0
row() { rows+=("$(printf '%-44s %s' "$1" "$2")"); }
log=$(mktemp)
trap 'rm -f "$log"' EXIT
golden() { # name, then the command that runs the golden test
    local name=$1; shift
    if "$@" >"$log" 2>&1; then row "$name" "match (golden digests)"; else row "$name" "MISMATCH (see output above)"; tail -20 "$log"; failed=1; fi
}
golden "x86_64 debug"                 cargo test --test golden
golden "x86_64 release"               cargo test --release --test golden
golden "x86_64 release, target-cpu=native" env RUSTFLAGS="-C target-cpu=native" cargo test --release --test golden --target-dir target/native
golden "x86_64 release, fat LTO"      cargo test --profile release-lto --test golden
golden "x86_64 release, glibc -FMA,-AVX2" env GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA,-AVX2 cargo test --release --test golden
for t in aarch64-unknown-linux-gnu i686-unknown-linux-gnu; do
    arch=${t%%-*}; [ "$arch" = i686 ] && qemu=qemu-i386 || qemu=qemu-$arch
    gcc=$([ "$arch" = i686 ] && echo i686-linux-gnu-gcc || echo "$arch-linux-gnu-gcc")
    if rustup target list --installed 2>/dev/null | grep -qx "$t" && command -v "$qemu" >/dev/null && command -v "$gcc" >/dev/null; then
        up=$(echo "$t" | tr 'a-z-' 'A-Z_')
        golden "$t (qemu-user)" env "CARGO_TARGET_${up}_LINKER=$gcc" "CARGO_TARGET_${up}_RUNNER=$qemu -L /usr/${gcc%-gcc}" \
            cargo test --release --test golden --target "$t"
    else
        row "$t (qemu-user)" "skipped: target unavailable (rustup target, $gcc or $qemu missing)"
    fi
done
if rustup target list --installed 2>/dev/null | grep -qx wasm32-wasip1 && command -v wasmtime >/dev/null; then
    golden "wasm32-wasip1 (wasmtime)" env CARGO_TARGET_WASM32_WASIP1_RUNNER=wasmtime cargo test --release --test golden --target wasm32-wasip1
elif rustup target list --installed 2>/dev/null | grep -qx wasm32-wasip1 && node -e "require('node:wasi')" 2>/dev/null; then
    golden "wasm32-wasip1 (Node's WASI)" env "CARGO_TARGET_WASM32_WASIP1_RUNNER=node --no-warnings $PWD/scripts/wasi-run.mjs" cargo test --release --test golden --target wasm32-wasip1
else
    row "wasm32-wasip1" "skipped: target unavailable (rustup target add wasm32-wasip1; wasmtime or Node >= 20 missing)"
fi
cargo build --release -p grains-cli >/dev/null 2>&1
if out=$(target/release/grains audit --quick 2>&1); then row "grains audit --quick" "$(echo "$out" | tail -1)"; else row "grains audit --quick" "FAILED: $(echo "$out" | tail -1)"; failed=1; fi
for t in checkpoint accumulator scene; do
    if out=$(target/release/grains fuzz --target "$t" --seconds "$fuzz_s" 2>&1); then row "fuzz $t" "$out"; else row "fuzz $t" "FAILED: $out"; failed=1; fi
done
echo
printf '%-44s %s\n' "configuration" "result"
printf '%s\n' "${rows[@]}"
exit $failed
