#!/bin/sh
# paper.sh BUILD_DIR DATA_DIR OUT_DIR — `make paper`: the paper's experiments on the repo's
# skulls (docs/paper.md). Runs the resampling (Table 3) and morphing (Tables 1-2) programs
# (the morphs twice: R2 sized on SWKDD's S(R1, R2) as the paper, and on the spectrum's),
# describes every skull once and draws its similarity heat map under each reading with
# `swkdd matrix` (Figs 7-8), runs the ROC program (Fig 10) when this build has it, and
# writes OUT_DIR/REPORT.md from what they printed (bench/paper_report.py). The raw tables
# stay in BUILD_DIR/paper-work; OUT_DIR gets the report and its PNG figures only.
# Every step is seeded or free of randomness, and nothing timed enters the report, so one
# commit gives the same report twice.
# For a reduced run (tests/paper.test.sh): PAPER_WORK names the scratch folder,
# PAPER_RESAMPLE_ARGS and PAPER_MORPH_ARGS are added to the two programs' options, and
# PAPER_ROC_PROGRAM replaces $B/bench/bench_roc.
set -eu
B=${1:?usage: paper.sh BUILD_DIR DATA_DIR OUT_DIR}
DATA=${2:?usage: paper.sh BUILD_DIR DATA_DIR OUT_DIR}
OUT=${3:?usage: paper.sh BUILD_DIR DATA_DIR OUT_DIR}
WORK=${PAPER_WORK:-$B/paper-work}
ROC=${PAPER_ROC_PROGRAM:-$B/bench/bench_roc}
READINGS="spectrum swkdd wkdd_cdf wkdd_svd"

rm -rf "$WORK"
mkdir -p "$WORK/descriptors" "$OUT"
for r in $READINGS; do rm -f "$OUT/heatmap_$r.png"; done
rm -f "$OUT/roc.png" "$OUT/REPORT.md"

echo "paper: resampling (Table 3)"
# shellcheck disable=SC2086 # the extra options are words
"$B/bench/paper_resample" "$DATA" ${PAPER_RESAMPLE_ARGS:-} >"$WORK/resample.tsv"
echo "paper: morphing (Tables 1-2)"
# shellcheck disable=SC2086
"$B/bench/paper_morph" "$DATA" ${PAPER_MORPH_ARGS:-} >"$WORK/morph.tsv"
echo "paper: morphing, the control sized on the spectrum"
# shellcheck disable=SC2086
"$B/bench/paper_morph" "$DATA" --size-on spectrum ${PAPER_MORPH_ARGS:-} \
    >"$WORK/morph_spectrum.tsv"

echo "paper: heat maps (Figs 7-8)"
for f in "$DATA"/*; do
    case "$f" in *.obj|*.ply|*.stl|*.off|*.OBJ|*.PLY|*.STL|*.OFF) ;; *) continue ;; esac
    name=$(basename "$f"); name=${name%.*}
    "$B/swkdd" describe "$f" --json --no-timings >"$WORK/descriptors/$name.json" \
        2>>"$WORK/describe.log"
done
for r in $READINGS; do
    "$B/swkdd" matrix "$WORK"/descriptors/*.json --variant "$r" --tsv \
        --png "$OUT/heatmap_$r.png" >"$WORK/matrix_$r.tsv" 2>>"$WORK/matrix.log"
done

# The ROC program writes roc.png, roc_points.tsv and roc_summary.tsv into its folder. A
# failure is written into the report (roc_status) and fails the command after the report.
mkdir -p "$WORK/roc"
roc_rc=0
if [ -x "$ROC" ]; then
    echo "paper: ROC (Fig 10), output in $WORK/roc.log"
    "$ROC" "$DATA" "$WORK/roc" >"$WORK/roc.log" 2>&1 || roc_rc=$?
    if [ "$roc_rc" -eq 0 ] && [ -s "$WORK/roc/roc_summary.tsv" ] && [ -s "$WORK/roc/roc.png" ]; then
        cp "$WORK/roc/roc.png" "$OUT/roc.png"
        echo ok >"$WORK/roc_status"
    else
        [ "$roc_rc" -ne 0 ] || roc_rc=1
        echo "paper: $ROC failed or wrote no roc_summary.tsv and roc.png:" >&2
        tail -n 5 "$WORK/roc.log" >&2
        rm -f "$WORK/roc/roc_summary.tsv"
        echo "failed (exit status $roc_rc, or no roc_summary.tsv and roc.png)" >"$WORK/roc_status"
    fi
else
    echo "paper: no $ROC in this build: the report says the ROC is missing"
    echo absent >"$WORK/roc_status"
fi

python3 bench/paper_report.py "$WORK" "$OUT" "$ROC" "$DATA"
echo "paper: wrote $OUT/REPORT.md"
exit "$roc_rc"
