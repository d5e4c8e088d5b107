#!/bin/sh
# paper.test.sh — `make paper` in a reduced run: bench/paper.sh on two small skulls (one
# resampled from 2,500 vertices, one morph sequence at 1,500, sized on SWKDD and on the
# spectrum), run twice. Checks the
# matrices (symmetric, ones on the diagonal, similarities in (0, 1]), the resampled vertex
# counts, the morph's S(R1, R2) within its tolerance of the target, the two runs equal
# byte for byte (tables, report, heat maps), the report's sections and its ROC section
# without the ROC program, with one that fails and from a summary table, and the programs'
# usage errors.
# Runs from the repo root; SWKDD_BIN names the binary (tests/run.sh sets it), whose folder
# holds bench/paper_resample and bench/paper_morph.
BIN=${SWKDD_BIN:-build/swkdd}
B=$(dirname "$BIN")
DATA=${SWKDD_DATA:-data/skulls}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
. tests/contract.sh
below() { awk -v x="$1" -v y="$2" 'BEGIN { exit !(x + 0 < y + 0) }'; }

mkdir -p "$T/data"
for f in openforge_skull_c.stl odedstein_skull_low.obj; do
    ln -s "$(cd "$DATA" && pwd)/$f" "$T/data/$f"
done
export PAPER_RESAMPLE_ARGS="--only openforge_skull_c --min-vertices 0 --source-vertices 2500"
export PAPER_MORPH_ARGS="--skulls openforge_skull_c.stl --seeds 1 --vertices 1500"
export PAPER_ROC_PROGRAM="$T/no_bench_roc"
paper_run() { PAPER_WORK="$T/work$1" bench/paper.sh "$B" "$T/data" "$T/out$1" >"$T/log$1" 2>&1; }

if paper_run 1; then ok; else bad "paper.sh failed: $(tail -c 600 "$T/log1")"; fi
if paper_run 2; then ok; else bad "paper.sh failed again: $(tail -c 600 "$T/log2")"; fi
for f in work/resample.tsv work/morph.tsv work/morph_spectrum.tsv work/matrix_swkdd.tsv \
         out/REPORT.md out/heatmap_spectrum.png out/heatmap_swkdd.png out/heatmap_wkdd_cdf.png \
         out/heatmap_wkdd_svd.png; do
    a=$T/$(echo "$f" | sed 's|/|1/|'); b=$T/$(echo "$f" | sed 's|/|2/|')
    if [ -s "$a" ] && cmp -s "$a" "$b"; then ok
    else bad "$f differs between two runs or is empty"; fi
done
for r in spectrum swkdd wkdd_cdf wkdd_svd; do
    if head -c 8 "$T/out1/heatmap_$r.png" | od -An -c | grep -q 'P   N   G'; then ok
    else bad "heatmap_$r.png is not a PNG"; fi
done
if cmp -s "$T/out1/heatmap_swkdd.png" "$T/out1/heatmap_spectrum.png"; then
    bad "the swkdd and spectrum heat maps are the same picture"; else ok; fi

# matrix_checks FILE READING_COL ROW_COL COL_COL SIM_COL: every matrix of FILE (one per
# skull, the second column (vertices or seed) and reading) is square and symmetric, has ones
# on its diagonal and similarities in (0, 1]; prints problems, nothing when all hold.
matrix_checks() {
    awk -F'\t' -v rc="$2" -v ic="$3" -v jc="$4" -v sc="$5" 'NR > 1 {
        key = $1 "/" $2 "/" $rc; s[key, $ic, $jc] = $sc; keys[key] = 1; n[key]++
        if ($ic == $jc && $sc != "1.000000") print "diagonal " key " " $ic ": " $sc
        if (!($sc > 0 && $sc <= 1)) print "out of (0, 1]: " key " " $ic " " $jc ": " $sc
    } END {
        for (key in keys) {
            m = int(sqrt(n[key]) + 0.5); if (m * m != n[key]) print "not square: " key
            for (i = 0; i < m; i++) for (j = 0; j < m; j++)
                if (s[key, i, j] != s[key, j, i]) print "asymmetric " key " " i " " j
        }
        if (!length(keys)) print "no matrix"
    }' "$1"
}
problems=$(matrix_checks "$T/work1/resample.tsv" 3 4 5 10)
if [ -z "$problems" ]; then ok; else bad "resampling matrices: $problems"; fi
rows=$(awk -F'\t' 'NR > 1' "$T/work1/resample.tsv" | wc -l)
if [ "$rows" -eq 100 ]; then ok; else bad "resample.tsv has $rows cells, want 4 readings x 25"; fi
rows=$(awk -F'\t' 'NR > 1' "$T/work1/morph.tsv" | wc -l)
if [ "$rows" -eq 144 ]; then ok; else bad "morph.tsv has $rows cells, want 4 readings x 36"; fi

# The resampled meshes have the fraction's vertex count (within 2 %), fewer at each step.
counts=$(awk -F'\t' 'NR > 1 && $3 == "spectrum" && $5 == 0 {
    want = $6 * $2; d = $8 - want; if (d < 0) d = -d
    if (d > 0.02 * want + 1) print "row " $4 ": " $8 " vertices for " want
    if (seen++ && $8 >= last) print "row " $4 ": " $8 " not below " last; last = $8
}' "$T/work1/resample.tsv")
if [ -z "$counts" ]; then ok; else bad "resampled vertex counts: $counts"; fi
if awk -F'\t' 'NR == 2 { exit !($2 <= 2500 && $2 >= 2400) }' "$T/work1/resample.tsv"; then ok
else bad "--source-vertices 2500 was not applied: $(sed -n 2p "$T/work1/resample.tsv")"; fi

# The morphs: R2 within the tolerance of the target under the reading it was sized on, and
# the matrix says so too; the control's R2 (sized on the spectrum) is a smaller deformation.
for sized in swkdd:morph spectrum:morph_spectrum; do
    reading=${sized%%:*}; file=$T/work1/${sized#*:}.tsv
    problems=$(matrix_checks "$file" 12 13 14 17)
    if [ -z "$problems" ]; then ok; else bad "$file matrices: $problems"; fi
    target=$(awk -F'\t' -v r="$reading" 'NR > 1 && $12 == r && $13 == 0 && $14 == 5 {
        d = $7 - $5; if (d < 0) d = -d
        ok = $8 == 1 && d <= $6 && $7 == $17 && $18 == r && $3 <= 1500 && $4 > 0
        print ok ? "yes" : "no: " $0 }' "$file")
    if [ "$target" = yes ]; then ok; else bad "S(R1, R2) under $reading not on target: $target"; fi
done
a_swkdd=$(awk -F'\t' 'NR == 2 { print $4 }' "$T/work1/morph.tsv")
a_spectrum=$(awk -F'\t' 'NR == 2 { print $4 }' "$T/work1/morph_spectrum.tsv")
if below "$a_spectrum" "$a_swkdd"; then ok
else bad "R2 sized on the spectrum (A = $a_spectrum) not smaller than on SWKDD (A = $a_swkdd)"; fi

# The report: its sections, and the ROC section said to be missing.
R=$T/out1/REPORT.md
for s in "## 1. Resampling" "## 2. Morphing" "## 3. Similarity heat maps" \
         "## 4. Sex classification ROC" "Control: R2 sized on the spectrum" \
         "heatmap_wkdd_svd.png" "paper (Table 3, SWKDD)\*\* | \*\*0.959\*\* |" \
         "Not produced in this build" "$T/no_bench_roc"; do
    expect_grep "$s" "$R" "the report has '$s'"
done
cell=$(awk -F'\t' 'NR > 1 && $3 == "spectrum" && $4 == 0 && $5 == 4 { printf "%.3f", $10 }' \
    "$T/work1/resample.tsv")
expect_grep "| openforge_skull_c | .* | $cell | " "$R" \
    "the resampling table shows S(1, 0.05) = $cell"
if [ -e "$T/out1/roc.png" ]; then bad "a roc.png without the ROC program"; else ok; fi

# The ROC section from a summary table (written here: the generator's reading of it).
mkdir -p "$T/work1/roc"
printf '%s\n' "strength	reading	auc	auc_lo	auc_hi	n_female	n_male	chosen_C	chosen_gamma" \
    "strong	swkdd	0.97	0.94	0.99	40	40	1	0.5" \
    "strong	wkdd_cdf	0.90	0.85	0.93	40	40	4	0.25" \
    "strong	wkdd_svd	0.96	0.92	0.98	40	40	2	1" \
    "weak	swkdd	0.40	0.30	0.50	40	40	1	0.5" \
    "weak	wkdd_cdf	0.41	0.31	0.51	40	40	4	0.25" \
    "weak	wkdd_svd	0.73	0.64	0.82	40	40	2	1" >"$T/work1/roc/roc_summary.tsv"
mkdir -p "$T/gen"
if python3 bench/paper_report.py "$T/work1" "$T/gen" "$T/bench_roc" "$T/data" 2>"$T/err"; then ok
else bad "paper_report.py with a ROC summary: $(head -c 400 "$T/err")"; fi
expect_grep "| strong | swkdd | 0.970 | 0.940–0.990 | 40 | 40 | 1 | 0.5 |" "$T/gen/REPORT.md" \
    "the ROC table row"
expect_grep "strong: SWKDD's AUC 0.970 is above wkdd_cdf 0.900, its interval clear of it; above \
wkdd_svd 0.960, the intervals overlapping (no order established)\." \
    "$T/gen/REPORT.md" "the paper's claim is checked against each reading's interval"
expect_grep "weak: SWKDD's AUC 0.400 is not above wkdd_cdf 0.410, the intervals overlapping \
(no order established); below wkdd_svd 0.730, its interval clear of it\." \
    "$T/gen/REPORT.md" "a reading whose interval clears SWKDD's from above is named"
if grep -q "Not produced" "$T/gen/REPORT.md"; then bad "ROC said missing with a summary"
else ok; fi

# A ROC program that fails: the report says so, and the command fails after writing it.
printf '#!/bin/sh\necho "bench_roc: cannot train" >&2\nexit 3\n' >"$T/failing_roc"
chmod +x "$T/failing_roc"
if PAPER_ROC_PROGRAM="$T/failing_roc" paper_run 3; then bad "paper.sh ignored a failed ROC program"
else ok; fi
expect_grep "ran and failed (exit status 3" "$T/out3/REPORT.md" "the report names the ROC failure"
expect_grep "bench_roc: cannot train" "$T/log3" "the ROC program's message is shown"
if [ -e "$T/out3/roc.png" ]; then bad "a roc.png from a failed ROC program"; else ok; fi

# Usage and input errors.
expect_exit 2 "paper_resample without a folder" "$B/bench/paper_resample"
expect_exit 2 "paper_resample --threads 3" "$B/bench/paper_resample" "$T/data" --threads 3
expect_exit 1 "paper_resample with no skull that qualifies" "$B/bench/paper_resample" "$T/data"
expect_grep "no skull in $T/data has 20000 vertices or more" "$T/err" "the empty selection is named"
expect_exit 2 "paper_morph --seeds 0" "$B/bench/paper_morph" "$T/data" --seeds 0
expect_exit 2 "paper_morph --target 1.5" "$B/bench/paper_morph" "$T/data" --target 1.5
expect_exit 1 "paper_morph with a missing skull" "$B/bench/paper_morph" "$T/data" \
    --skulls nothere.obj
expect_grep "nothere.obj" "$T/err" "the missing skull is named"

echo "paper.test.sh: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
