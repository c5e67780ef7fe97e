#!/usr/bin/env bash
# Regenerates docs/EXPERIMENTS.md, "Video": bilateral against adaptive (σv = ∞, the
# Vanderhaeghe-style baseline) video stippling on the clips of Debian's opencv-doc (vtest.avi,
# tree.avi, Megamind.avi): the table of temporal coherence and quality, the per-frame edge
# comparison, the still sheet and a short clip. Tables go to standard output as markdown, pictures
# and the clip to docs/img.
#
#   scripts/experiments/video.sh                       # from the repository root, after `make`
#   BBN=/path/to/bbn KEEP=/tmp/video MAX_FRAMES=60 scripts/experiments/video.sh
#
# BBN: the binary (default build/bbn). IMG: where the pictures go (default docs/img). KEEP: keep
# the reports there (default: a temporary directory). THREADS: --threads (default 2). N: dots
# (default 20000). MAX_FRAMES: frames per clip (default 100). CLIPS: default "vtest tree
# Megamind". VIDEOS: a folder holding the clips (default: opencv-doc is fetched with
# `apt-get download` and unpacked in the work folder). Needs jq.
set -euo pipefail

BBN=${BBN:-build/bbn}
IMG=${IMG:-docs/img}
THREADS=${THREADS:-2}
N=${N:-20000}
MAX_FRAMES=${MAX_FRAMES:-100}
read -r -a CLIPS <<<"${CLIPS:-vtest tree Megamind}"

source "$(dirname "$0")/lib.sh"
setup_work
if [[ -z ${VIDEOS:-} ]]; then
  VIDEOS=$WORK/opencv-doc/usr/share/doc/opencv-doc/examples/data
  if [[ ! -d $VIDEOS ]]; then
    (cd "$WORK" && apt-get download opencv-doc >/dev/null 2>&1)
    dpkg-deb -x "$WORK"/opencv-doc_*.deb "$WORK/opencv-doc"
  fi
fi

# run TAG ARGS...: one `bbn video` run with its report in $WORK/TAG.json (kept with KEEP).
run() {
  local tag=$1
  shift
  [[ -s $WORK/$tag.json ]] && return 0
  "$BBN" video "$@" --threads "$THREADS" --report "$WORK/$tag.json" >/dev/null 2>"$WORK/$tag.err"
}

echo "| clip | size | metric | frames | frames/s | mean survival | min survival | ρ min | ρ mean | count (÷N) | edge fraction | tone PSNR | flicker (input) | flicker ratio |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for clip in "${CLIPS[@]}"; do
  for metric in bilateral adaptive; do
    run "$clip-$metric" "$VIDEOS/$clip.avi" -n "$N" --metric "$metric" --max-frames "$MAX_FRAMES" \
      -o "$WORK/$clip-$metric.avi"
    jq -r --arg clip "$clip" --arg m "$metric" --argjson n "$N" '
      def r(d): (. * pow(10; d) | round) / pow(10; d);
      "| \($clip) | \(.width)×\(.height) | \($m) | \(.frames) | \(.frames_per_second | r(1)) | \(.mean_survival | r(3)) | \(.min_survival | r(3)) | \(.rho_min | r(3)) | \(.rho_mean | r(3)) | \(.count_min / $n | r(3))–\(.count_max / $n | r(3)) | \(.edge_fraction_mean | r(3)) (area \(.edge_area_fraction_mean | r(3))) | \(.tone_psnr_mean | r(2)) | \(.flicker | r(4)) (\(.flicker_input | r(4))) | \(.flicker_ratio | r(2)) |"' \
      "$WORK/$clip-$metric.json"
  done
done

echo
echo "| clip | frames with a higher edge fraction, bilateral vs adaptive | flicker bilateral / adaptive |"
echo "|---|---|---|"
for clip in "${CLIPS[@]}"; do
  jq -s -r --arg clip "$clip" '
    [.[0].per_frame, .[1].per_frame] as [$b, $a]
    | ([range(0; $b | length) | select($b[.].edge_fraction > $a[.].edge_fraction)] | length) as $w
    | "| \($clip) | \($w) of \($b | length) | \((.[0].flicker / .[1].flicker * 1000 | round) / 1000) |"' \
    "$WORK/$clip-bilateral.json" "$WORK/$clip-adaptive.json"
done

# The still sheet (three frames, bilateral above adaptive) and a short clip for the docs.
"$BBN" video "$VIDEOS/vtest.avi" -n "$N" --compare "$IMG/video_vtest_compare.png" \
  --stills 0,40,80 --max-frames 81 --threads "$THREADS" >/dev/null 2>"$WORK/sheet.err"
# tree.avi is 320×240: 5,000 dots, drawn at 1.5× on the sheet.
"$BBN" video "$VIDEOS/tree.avi" -n 5000 --compare "$IMG/video_tree_compare.png" --panel 480 \
  --stills 0,20,40 --max-frames 41 --threads "$THREADS" >/dev/null 2>"$WORK/sheet-tree.err"
"$BBN" video "$VIDEOS/vtest.avi" -n 8000 --max-frames 75 --scale 0.5 \
  -o "$IMG/video_vtest_bilateral.mp4" --threads "$THREADS" >/dev/null 2>"$WORK/clip.err"
