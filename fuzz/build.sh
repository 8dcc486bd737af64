#!/usr/bin/env bash
# Build the fuzz targets against the generated code of the default setup.
#   fuzz/build.sh [BUILD_DIR]   -> BUILD_DIR/fuzz/<target>      (libFuzzer + ASan + UBSan)
#                                  BUILD_DIR/fuzz/cov/<target>  (source-based coverage, -O0)
# The harness itself is built without comparison tracing: its own loops and bookkeeping are
# nothing the fuzzer needs to solve, and tracing them cost half of every execution.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
gen=$build/gen
[ -f "$gen/manifest.json" ] || python3 -m sewt.host.cli generate --out "$gen" >/dev/null
out=$build/fuzz
mkdir -p "$out/cov" "$out/obj"
common=(-std=c99 -g -ffp-contract=off -D_POSIX_C_SOURCE=200809L -fno-pie -I"$gen"
        -I"$root/target_c" -I"$root/target_c/xcp")
san=(-O2 -fsanitize=address,undefined -fno-sanitize-recover=undefined)
cov=(-O0 -fsanitize=fuzzer -fprofile-instr-generate -fcoverage-mapping -no-pie)
# SHA-256 has no branch on its data that a fuzzer could steer (a wrong key is one compare
# at the end): sanitised but not coverage-instrumented, it stops costing a third of every
# execution that reaches UNLOCK.
plain() { # SOURCE OBJECT
    clang "${common[@]}" "${san[@]}" -c "$1" -o "$2"
}
build_target() { # NAME HARNESS SOURCES...
    local name=$1 harness=$2 srcs=() objs=()
    shift 2
    for src in "$@"; do
        if [[ $src == *_sha256.c ]]; then
            plain "$src" "$out/obj/$(basename "$src" .c).o" && objs+=("$out/obj/$(basename "$src" .c).o")
        else
            srcs+=("$src")
        fi
    done
    clang "${common[@]}" "${san[@]}" -fsanitize=fuzzer-no-link -fno-sanitize-coverage=trace-cmp \
        -c "$harness" -o "$out/obj/$name.o"
    clang "${common[@]}" "${san[@]}" -fsanitize=fuzzer -no-pie "$out/obj/$name.o" "${srcs[@]}" \
        "${objs[@]}" -o "$out/$name"
    clang "${common[@]}" "${cov[@]}" "$harness" "$@" -o "$out/cov/$name"
}
build_target fuzz_cannelloni "$root/fuzz/fuzz_cannelloni.c" "$root/target_c/cannelloni.c" \
    "$gen/sewt_can_daq.c"
build_target fuzz_xcp "$root/fuzz/fuzz_xcp.c" "$root"/target_c/xcp/*.c
# Seeds: fixed ones from fuzz/seeds, and XCP sessions in the harness's grammar.
rm -rf "$out/seeds" && mkdir -p "$out/seeds"
cp -r "$root/fuzz/seeds/." "$out/seeds/"
python3 "$root/fuzz/make_seeds.py" "$out/fuzz_xcp" "$out/seeds/xcp"
echo "$out"
