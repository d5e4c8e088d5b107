#!/bin/sh
# calibrate.sh DUMP.tsv > bench/calibration.tsv — the calibration table the daemon embeds
# (server/calibration.h), from `bench_accuracy --dump`'s rows. For every ranking and every
# similarity s on a grid of 0.01: the share of impostor pairs (query and gallery skull of
# different identities, by geometry) with similarity >= s, and the share of genuine ones.
# Only the bench's own rankings that the library offers are kept (the reference reading,
# which is not a variant, is left out).
set -eu
dump=$1
echo "# bench/calibration.tsv — written by bench/calibrate.sh from make bench-accuracy's"
echo "# genuine and impostor pairs ($(date -u +%Y-%m-%d)); do not edit by hand."
echo "# variant	similarity	impostor_rate	genuine_rate	impostors	genuines"
awk -F'\t' '
NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
{
    r = $col["ranking"]; g = $col["genuine"]; s = $col["similarity"] + 0
    if (r !~ /^(swkdd|wkdd_cdf|wkdd_svd|spectrum)$/) next
    b = int(s * 100 + 1e-9); if (b > 100) b = 100; if (b < 0) b = 0
    if (g == 1) { gen[r, b]++; ng[r]++ } else { imp[r, b]++; ni[r]++ }
    seen[r] = 1
}
END {
    for (r in seen) {
        ci = 0; cg = 0
        for (b = 100; b >= 0; b--) { ci += imp[r, b]; cg += gen[r, b]; fi[b] = ci; fg[b] = cg }
        for (b = 0; b <= 100; b++)
            printf "%s\t%.2f\t%.6f\t%.6f\t%d\t%d\n", r, b / 100, ni[r] ? fi[b] / ni[r] : 0,
                   ng[r] ? fg[b] / ng[r] : 0, ni[r], ng[r]
    }
}' "$dump" | sort -k1,1 -k2,2n
