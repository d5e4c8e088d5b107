/*
 * verification_score.c — the verified search's score (see verification_score.h): the
 * median distance of the query's vertices to the candidate's surface, divided by the
 * candidate's RMS radius.
 */
#include "verification_score.h"

#include <math.h>

double verification_score(const swkdd_alignment *alignment, const swkdd_mesh *query,
                          const swkdd_mesh *candidate)
{
    (void)query;
    (void)candidate;
    const swkdd_align_figures *f = alignment ? swkdd_alignment_figures(alignment) : NULL;
    if (!f || !isfinite(f->median_rel) || f->median_rel < 0)
        return -1.0;
    return f->median_rel;
}

const char *verification_score_name(void)
{
    return "median_rel";
}
