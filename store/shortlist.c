/*
 * shortlist.c — the verification shortlist's rule (see shortlist.h).
 */
#include "shortlist.h"

#include <string.h>

static int taken(const char *const *out, int count, const char *id)
{
    for (int i = 0; i < count; i++)
        if (!strcmp(out[i], id))
            return 1;
    return 0;
}

int shortlist_interleave(const char *const *a, int na, const char *const *b, int nb, int n,
                         const char **out)
{
    int count = 0;
    /* quadratic in n: at most the wider search's SCREEN_MAX (200), 40,000 comparisons */
    for (int i = 0; count < n && (i < na || i < nb); i++) {
        if (i < na && !taken(out, count, a[i]))
            out[count++] = a[i];
        if (count < n && i < nb && !taken(out, count, b[i]))
            out[count++] = b[i];
    }
    return count;
}
