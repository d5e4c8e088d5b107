#!/bin/sh
# identities.sh [BUILD_DIR] — fills the figure columns of bench/identities.tsv from
# geometry: `swkdd align` in both directions for every pair of files in data/skulls, each
# pair's figures taken from the direction with the larger median distance: one skull
# must fit the other both ways round. The better direction alone would let a small mesh
# shrunk onto a patch of a big one pass (clayscan onto the rat: median 1.7 %, the rat
# onto clayscan 10 %). Each file's closest other file is the one with the smallest such
# median. The identity column is never changed; the script checks it against the
# thresholds below (one skull iff median < 2 % and p90 < 5 % of the fixed mesh's RMS
# radius) and exits 1, naming the pair, where the geometry disagrees.
# All pairs' figures go to bench/identities_pairs.tsv.
set -eu
B=${1:-build}
BIN=$B/swkdd
DATA=data/skulls
TSV=bench/identities.tsv
PAIRS=bench/identities_pairs.tsv
MEDIAN_MAX=2
P90_MAX=5
[ -x "$BIN" ] || { echo "identities.sh: $BIN not built (make $BIN)" >&2; exit 2; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT

files=$(awk -F'\t' '!/^#/ && $1 != "file" {print $1}' "$TSV")
# one line per ordered pair: moving fixed median_pct p90_pct
for a in $files; do
    for b in $files; do
        [ "$a" = "$b" ] && continue
        "$BIN" align "$DATA/$a" "$DATA/$b" >"$tmp/out" 2>"$tmp/err" || {
            echo "identities.sh: swkdd align $a $b failed: $(cat "$tmp/err")" >&2; exit 1; }
        awk -v a="$a" -v b="$b" '
            /^  median/ {gsub(/[()]/, "", $3); m = $3}
            /^  p90/    {gsub(/[()]/, "", $3); p = $3}
            END {printf "%s\t%s\t%s\t%s\n", a, b, m, p}' "$tmp/out" >>"$tmp/directed"
    done
done

# the worse direction of each unordered pair
awk -F'\t' '{
    key = ($1 < $2) ? $1 "\t" $2 : $2 "\t" $1
    if (!(key in m) || $3 + 0 > m[key] + 0) { m[key] = $3; p[key] = $4 }
} END { for (k in m) printf "%s\t%s\t%s\n", k, m[k], p[k] }' "$tmp/directed" |
    sort >"$tmp/pairs"

{
    echo "# bench/identities_pairs.tsv — written by bench/identities.sh: every pair of files in"
    echo "# data/skulls aligned both ways by swkdd align; the direction with the larger median."
    echo "# Distances in % of the fixed mesh's RMS radius."
    printf "file_a\tfile_b\tmedian_pct\tp90_pct\n"
    cat "$tmp/pairs"
} >"$PAIRS"

# identity of each file, then check every pair against the thresholds
awk -F'\t' -v mmax="$MEDIAN_MAX" -v pmax="$P90_MAX" '
    FNR == NR { if ($0 !~ /^#/ && $1 != "file") id[$1] = $2; next }
    {
        same_id = id[$1] == id[$2]
        same_geo = ($3 + 0 < mmax) && ($4 + 0 < pmax)
        if (same_id != same_geo) {
            printf "identities.sh: %s and %s: identities %s / %s but median %s %%, p90 %s %%\n",
                   $1, $2, id[$1], id[$2], $3, $4 > "/dev/stderr"
            bad = 1
        }
    }
    END { exit bad }' "$TSV" "$tmp/pairs" || { echo "identities.sh: $TSV left as it was" >&2; exit 1; }

# closest other file of each file, and the table rewritten (header and first two columns kept)
awk -F'\t' '{print $1 "\t" $2 "\t" $3 "\t" $4; print $2 "\t" $1 "\t" $3 "\t" $4}' "$tmp/pairs" |
    sort -t"$(printf '\t')" -k1,1 -k3,3g | awk -F'\t' '!seen[$1]++' >"$tmp/closest"
# the widest one-skull pair and the closest pair of different skulls, for the header
spread=$(awk -F'\t' '
    FNR == NR { if ($0 !~ /^#/ && $1 != "file") id[$1] = $2; next }
    id[$1] == id[$2] { if ($3 > gm) gm = $3; if ($4 > gp) gp = $4; next }
    { if (im == "" || $3 + 0 < im) im = $3; if (ip == "" || $4 + 0 < ip) ip = $4 }
    END { printf "%s\t%s\t%s\t%s", gm, gp, im, ip }' "$TSV" "$tmp/pairs")
awk -F'\t' -v OFS='\t' -v mmax="$MEDIAN_MAX" -v pmax="$P90_MAX" -v spread="$spread" '
    FNR == NR { c[$1] = $2; m[$1] = $3; p[$1] = $4; next }
    /^# The figure columns are/ || /^# Thresholds/ || /^#   / { next }
    /^#/ { print; next }
    $1 == "file" {
        split(spread, s, "\t")
        print "# Thresholds (bench/identities.sh): two files show one skull iff, aligned both ways"
        print "#   round (the worse way counts), the median distance is < " mmax " % and the 90th"
        print "#   percentile < " pmax " % of the fixed mesh RMS radius. All pairs are checked against"
        print "#   them (bench/identities_pairs.tsv). Measured: one-skull pairs at most median " s[1] " %,"
        print "#   p90 " s[2] " %; pairs of different skulls at least median " s[3] " %, p90 " s[4] " %."
        print; next
    }
    { print $1, $2, c[$1], m[$1], p[$1] }' "$tmp/closest" "$TSV" >"$tmp/tsv"
mv "$tmp/tsv" "$TSV"
echo "identities.sh: $TSV and $PAIRS written from $(wc -l <"$tmp/directed") alignments"
