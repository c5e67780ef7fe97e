#!/usr/bin/env bash
# Regenerates docs/EXPERIMENTS.md, "Cross-dimensional stylization": the four methods of the
# paper's Figure 10 (cross = Eq. 15, screen, object, plain) on CGAL demo meshes turning in front of
# the camera — the table of temporal coherence, screen-space spacing and line fidelity, the still
# sheets, σv and rotation-speed sweeps of the cross method, and a short clip. Tables go to
# standard output as markdown, pictures and the clip to docs/img.
#
#   scripts/experiments/animate.sh                     # from the repository root, after `make`
#   BBN=/path/to/bbn KEEP=/tmp/animate FRAMES=61 scripts/experiments/animate.sh
#
# BBN: the binary (default build/bbn). IMG: where the pictures go (default docs/img). KEEP: keep
# the reports there (default: a temporary directory). THREADS: --threads (default 2). N: samples
# (default 8000). FRAMES: frames per run (default 61). MESHES: default "elephant 3torus fandisk".
# CGAL_DATA: CGAL's demo data (default /usr/share/doc/libcgal-dev/data.tar.gz). Needs jq, tar.
set -euo pipefail

BBN=${BBN:-build/bbn}
IMG=${IMG:-docs/img}
THREADS=${THREADS:-2}
N=${N:-8000}
FRAMES=${FRAMES:-61}
CGAL_DATA=${CGAL_DATA:-/usr/share/doc/libcgal-dev/data.tar.gz}
read -r -a MESHES <<<"${MESHES:-elephant 3torus fandisk}"

source "$(dirname "$0")/lib.sh"
setup_work
for m in "${MESHES[@]}"; do
  [[ -s $WORK/$m.off ]] || tar -xzf "$CGAL_DATA" -O "data/meshes/$m.off" >"$WORK/$m.off"
done
last=$((FRAMES - 1))
stills="0,$((last / 2)),$last"

# run TAG ARGS...: one `bbn animate` run with its report in $WORK/TAG.json (kept with KEEP).
run() {
  local tag=$1
  shift
  [[ -s $WORK/$tag.json ]] && return 0
  "$BBN" animate "$@" --threads "$THREADS" --report "$WORK/$tag.json" >/dev/null 2>"$WORK/$tag.err"
}
# row LABEL FILTER FILE: a table row from a run summary (the object FILTER selects).
row() {
  jq -r --arg lab "$1" --argjson n "$N" "$2"' |
    def r(d): (. * pow(10; d) | round) / pow(10; d);
    "| \($lab) | \(.mean_survival | r(3)) | \(.min_survival | r(3)) | \(.rho_min | r(3)) | \(.rho_mean | r(3)) | \(.count_min / $n | r(2))–\(.count_max / $n | r(2)) | \(.silhouette_fraction_mean | r(3)) (\(.silhouette_area_fraction_mean | r(3))) | \(.crease_fraction_mean | r(3)) (\(.crease_area_fraction_mean | r(3))) | \(.tone_psnr_mean | r(2)) | \(.flicker | r(4)) |"' "$3"
}
header() {
  echo "| $1 | mean survival | min survival | ρ min | ρ mean | count (÷N) | silhouette fraction (area) | crease fraction (area) | tone PSNR | flicker |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
}

# The four methods side by side on the same frames: one --compare run per mesh (sheet + report).
header "mesh / method"
for m in "${MESHES[@]}"; do
  run "$m-compare" "$WORK/$m.off" -n "$N" --frames "$FRAMES" --compare "$IMG/animate_${m}_compare.png" \
    --stills "$stills"
  for k in 0 1 2 3; do
    method=$(jq -r ".methods[$k].method" "$WORK/$m-compare.json")
    row "$m / $method" ".methods[$k]" "$WORK/$m-compare.json"
  done
done

# σv of the cross method on the elephant: line fidelity against survival.
echo
header "elephant, cross, σv"
for sv in 9 20 40 80; do
  run "elephant-sv$sv" "$WORK/elephant.off" -n "$N" --frames "$FRAMES" --sigma-v "$sv" \
    -o "$WORK/elephant-sv$sv.avi"
  row "$sv" "." "$WORK/elephant-sv$sv.json"
done

# How fast the object turns: survival of cross and plain at 1, 2 (the default) and 4° a frame.
echo
header "elephant, method, °/frame"
for method in cross plain; do
  for deg in 1 2 4; do
    run "elephant-$method-$deg" "$WORK/elephant.off" -n "$N" --frames "$FRAMES" --method "$method" \
      --rotate "y:$deg" -o "$WORK/elephant-$method-$deg.avi"
    row "$method, $deg" "." "$WORK/elephant-$method-$deg.json"
  done
done

# Anti-aliased frames (the default, --supersample 2) against one ray a pixel.
echo
header "elephant, cross, rays a pixel"
for ss in 1 2 3; do
  run "elephant-ss$ss" "$WORK/elephant.off" -n "$N" --frames "$FRAMES" --supersample "$ss" \
    -o "$WORK/elephant-ss$ss.avi"
  row "$ss×$ss" "." "$WORK/elephant-ss$ss.json"
done

# A short clip of the cross method for the docs (half size, MP4).
"$BBN" animate "$WORK/elephant.off" -n "$N" --frames "$FRAMES" --scale 0.5 \
  -o "$IMG/animate_elephant_cross.mp4" --threads "$THREADS" >/dev/null 2>"$WORK/clip.err"
