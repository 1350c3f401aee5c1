#!/usr/bin/env bash
# Regenerate the bundled recordings of `templates record` (README, "Your own gesture trigger"):
#
#   data/record/make.sh    # session.csv, later.csv and later-truth.csv from ../shared/data/cmu
#
# A recording is a list of pieces, each either a CMU clip's frames `clip start end` (BVH frames at
# 120 Hz, end exclusive) or `hold SECONDS` (the previous piece's last frame repeated: a person
# standing still). Pieces of one clip follow each other in the clip, so a hold sits between two
# frames that are neighbours in the clip and every recording is continuous. Frames are kept at
# 30 Hz (every 4th) as `morphmatch convert` CSV, angles rounded to 0.01 degree, a time column in
# seconds.
#
# session.csv: still, two repetitions of "jump" (01_01, forward jumps, 2 s each), two of "punch"
# (02_05, punch/strike, 2 s each), a second of rest between repetitions, then 6.2 s of walking
# (07_07 then 07_08, one after the other) as the background. later.csv: a third repetition of each, with rests; later-truth.csv
# puts a point at the end of each (the repetition's end).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bin=${MORPHMATCH:-${CARGO_TARGET_DIR:-$root/target}/release/morphmatch}
cmu=${CMU:-$root/../shared/data/cmu}
step=4

# recording OUT PIECE...: each PIECE "clip start end" or "hold seconds".
recording() {
  local out=$1; shift
  local tmp; tmp=$(mktemp)
  : > "$tmp"
  local header="" last=""
  for piece in "$@"; do
    set -- $piece
    if [[ $1 == hold ]]; then
      local n; n=$(awk -v s="$2" -v st="$step" 'BEGIN { printf "%d", s * 120 / st }')
      for ((i = 0; i < n; i++)); do echo "$last" >> "$tmp"; done
    else
      local seg; seg=$("$bin" convert --start "$2" --end "$3" "$cmu/${1%%_*}/$1.bvh")
      header=$(head -n1 <<< "$seg")
      tail -n +2 <<< "$seg" | awk -F, -v OFS=, -v st="$step" '(NR - 1) % st == 0 {
        $1 = ""; s = ""; for (i = 2; i <= NF; i++) s = s "," (sprintf("%.2f", $i) + 0); print substr(s, 2) }' >> "$tmp"
      last=$(tail -n1 "$tmp")
    fi
  done
  { echo "$header"; awk -v st="$step" '{ printf "%.6f,%s\n", (NR - 1) * st / 120, $0 }' "$tmp"; } > "$out"
  rm -f "$tmp"
  echo "$(basename "$out"): $(($(wc -l < "$out") - 1)) frames" >&2
}

recording "$here/session.csv" \
  "01_01 240 241" "hold 1.5" "01_01 240 480" "hold 1" "01_01 480 720" "hold 1" \
  "02_05 240 241" "hold 1" "02_05 240 480" "hold 1" "02_05 480 720" "hold 1" \
  "07_07 1 380" "07_08 1 363"
recording "$here/later.csv" \
  "01_01 720 721" "hold 1.5" "01_01 720 960" "hold 1.5" \
  "02_05 720 721" "hold 1" "02_05 720 960" "hold 1.5"
# The end of each repetition in later.csv (frames at 30 Hz): after 1.5 s still, 2 s of jump; then
# 1.5 s still, 1 s still, 2 s of punch.
{
  echo "file,time_s,label"
  echo "later.csv,3.4667,jump"
  echo "later.csv,7.9667,punch"
} > "$here/later-truth.csv"
