#!/usr/bin/env bash
# Regenerate the demo's data (README, "Watching a live stream"):
#
#   data/demo/make.sh pack        # demo.mmpk from train.csv and train-truth.csv (templates build defaults)
#   data/demo/make.sh recordings  # train.csv, recording.csv and their truth from ../shared/data/cmu
#
# A recording is the segments of segments.txt one after the other, as `morphmatch convert` CSV
# (a time column at 120 Hz, angles rounded to 0.01 degree). Its truth (`file,time_s,label`) has a
# point at the end of every 150-frame (1.25 s) chunk of a segment (a tail of at least half a
# chunk is a chunk of its own), as `morphmatch templates segments --chunk` does for mocap6.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bin=${MORPHMATCH:-${CARGO_TARGET_DIR:-$root/target}/release/morphmatch}
cmu=${CMU:-$root/../shared/data/cmu}
chunk=150

recording() { # name truth-file
  local name=$1 rec=$here/$1.csv truth=$here/$2 n=0 first=1 seg
  seg=$(mktemp)
  : > "$rec"
  echo "file,time_s,label" > "$truth"
  while read -r which clip start end label; do
    [[ -z "$which" || "$which" == \#* || "$which" != "$name" ]] && continue
    "$bin" convert --start "$start" --end "$end" "$cmu/${clip%%_*}/$clip.bvh" > "$seg"
    if [[ $first == 1 ]]; then head -n1 "$seg" >> "$rec"; first=0; fi
    tail -n +2 "$seg" | awk -F, -v OFS=, -v n0="$n" '{
      $1 = sprintf("%.6f", (n0 + NR - 1) / 120)
      for (i = 2; i <= NF; i++) $i = sprintf("%.2f", $i) + 0
      print }' >> "$rec"
    local frames=$((end - start))
    awk -v n0="$n" -v f="$frames" -v c="$chunk" -v l="$label" -v file="$name.csv" 'BEGIN {
      k = int(f / c); if (f - k * c >= c / 2 || k == 0) k++
      for (i = 1; i <= k; i++) { e = (i == k) ? f : i * c; printf "%s,%.4f,%s\n", file, (n0 + e - 1) / 120, l } }' >> "$truth"
    n=$((n + frames))
  done < "$here/segments.txt"
  rm -f "$seg"
  echo "$name.csv: $n frames ($(awk -v n="$n" 'BEGIN { printf "%.1f", n / 120 }') s)" >&2
}

case ${1:-} in
  recordings)
    recording train train-truth.csv
    recording recording truth.csv
    ;;
  pack)
    cd "$here"
    "$bin" templates build --truth train-truth.csv train.csv -o demo.mmpk
    ;;
  *)
    echo "usage: $0 pack|recordings" >&2
    exit 2
    ;;
esac
