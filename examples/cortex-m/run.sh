#!/usr/bin/env bash
# The Cortex-M4F example end to end, from the current host code (docs/firmware.md):
#  1. build the host binary and, with it, a pack of 8 templates over 6 joints of the bundled CMU
#     clips (templates.csv) and the firmware's inputs (`morphmatch embed`) in generated/;
#  2. check that the expected events are what `morphmatch spot --json` prints for those files;
#  3. build the firmware (thumbv7em-none-eabihf), print its sections, run it under QEMU's
#     mps2-an386 with -icount shift=0; it exits non-zero unless its events equal the host's.
# Needs qemu-system-arm (Debian package) and the thumbv7em-none-eabihf target. CARGO_TARGET_DIR
# is honoured: the host builds there, the firmware in its cortex-m/ subfolder (by default
# ../../target and ./target).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
host_target=${CARGO_TARGET_DIR:-$root/target}
fw_target=${CARGO_TARGET_DIR:+$CARGO_TARGET_DIR/cortex-m}
fw_target=${fw_target:-$here/target}
gen=${MORPHMATCH_FW_INPUTS:-$here/generated}
joints=LeftArm,RightArm,LeftUpLeg,RightUpLeg,LeftLeg,RightLeg
clips=(07_01 09_01 02_04 06_08)
# The matcher evaluates every 4th frame (30 Hz at 120 Hz) and spends at most 1,800 units of
# work a frame (EMD cost-matrix cells; templates build --hop, --budget; docs/firmware.md),
# the least that keeps the 8 gestures of an unlimited matcher; both can be
# overridden. The pack records them: embed, spot and the firmware take them from it.
budget=${MORPHMATCH_FW_BUDGET:-1800}
hop=${MORPHMATCH_FW_HOP:-4}

cargo build -j2 --release --bin morphmatch --manifest-path "$root/Cargo.toml"
bin=$host_target/release/morphmatch
mkdir -p "$gen"
"$bin" templates build --manifest "$here/templates.csv" --joints "$joints" --per-label 2 \
  --hop "$hop" --budget "$budget" -o "$gen/templates.mmpk" >"$gen/templates.txt"
files=()
for c in "${clips[@]}"; do files+=("$root/data/cmu-demo/$c.bvh"); done
"$bin" embed --templates "$gen/templates.mmpk" --out "$gen" "${files[@]}"

# The expected events are `spot`'s, line for line (spot exits 1 when a file has no event).
: >"$gen/spot.jsonl"
for f in "${files[@]}"; do
  "$bin" spot --json --templates "$gen/templates.mmpk" "$f" >>"$gen/spot.jsonl" || [ $? -eq 1 ]
done
cmp "$gen/spot.jsonl" "$gen/expected.jsonl"
echo "expected.jsonl is morphmatch spot --json's output"

(cd "$here" && CARGO_TARGET_DIR=$fw_target MORPHMATCH_FW_INPUTS=$gen cargo build -j2 --release)
elf=$fw_target/thumbv7em-none-eabihf/release/morphmatch-cortex-m

size_tool=$(ls "$(rustc --print sysroot)"/lib/rustlib/*/bin/llvm-size 2>/dev/null | head -n 1 || true)
size_tool=${size_tool:-$(command -v llvm-size || command -v size || true)}
if [ -n "$size_tool" ]; then
  "$size_tool" -A "$elf" | awk '
    $1 ~ /^\.(vector_table|text|rodata|data|bss|uninit)$/ { print; s[$1] = $2 }
    END {
      printf "flash (vector table + text + rodata + data image) %d bytes; static RAM (data + bss) %d bytes\n",
        s[".vector_table"] + s[".text"] + s[".rodata"] + s[".data"], s[".data"] + s[".bss"]
    }'
  printf 'of the rodata: pack %d, stream %d, expected events %d bytes\n' \
    "$(wc -c <"$gen/pack.mmpk")" "$(wc -c <"$gen/stream.bin")" "$(wc -c <"$gen/expected.bin")"
fi

timeout 300 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
  -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf"
