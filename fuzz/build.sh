#!/usr/bin/env bash
# Build the fuzz targets against the generated code of the default setup.
#   fuzz/build.sh [BUILD_DIR]   -> BUILD_DIR/fuzz/<target>  (libFuzzer + ASan + UBSan)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
gen=$build/gen
[ -f "$gen/manifest.json" ] || python3 -m sewt.host.cli generate --out "$gen" >/dev/null
out=$build/fuzz
mkdir -p "$out"
flags=(-std=c99 -O1 -g -ffp-contract=off -fsanitize=fuzzer,address,undefined
       -fno-sanitize-recover=undefined -D_POSIX_C_SOURCE=200809L -I"$gen" -I"$root/target_c")
clang "${flags[@]}" "$root/fuzz/fuzz_cannelloni.c" "$root/target_c/cannelloni.c" \
    "$gen/sewt_can_daq.c" -o "$out/fuzz_cannelloni"
for t in "$root"/fuzz/fuzz_xcp*.c; do
    [ -e "$t" ] || continue
    name=$(basename "$t" .c)
    clang "${flags[@]}" -fno-pie -no-pie -I"$root/target_c/xcp" "$t" "$root"/target_c/xcp/*.c \
        -o "$out/$name"
done
# Seeds: fixed ones from fuzz/seeds, and XCP sessions addressed at the built binary.
mkdir -p "$out/seeds"
cp -r "$root/fuzz/seeds/." "$out/seeds/"
python3 "$root/fuzz/make_seeds.py" "$out/fuzz_xcp" "$out/seeds/xcp"
echo "$out"
