/*
 * calibration.c — the embedded calibration table (see calibration.h).
 *
 * Format of bench/calibration.tsv: '#' comment lines, then rows
 * `variant <TAB> similarity <TAB> impostor_rate <TAB> genuine_rate <TAB> impostors
 * <TAB> genuines` with similarity ascending from 0 to 1 within each variant. Parsed once,
 * on first use, under a pthread_once; a malformed table leaves every variant without
 * calibration (answers say null), never a wrong number.
 */
#include "calibration.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "embed.h"

EMBED(swkdd_calibration_tsv, "bench/calibration.tsv");

enum { CAL_MAX_ROWS = 256 };

typedef struct {
    int rows;
    double s[CAL_MAX_ROWS], fmr[CAL_MAX_ROWS], tmr[CAL_MAX_ROWS];
    long pairs;
} cal_table;

static cal_table tables[SWKDD_VARIANT_COUNT];
static pthread_once_t loaded = PTHREAD_ONCE_INIT;

static int parse_line(const char *line, const char *end)
{
    char name[32];
    double s, fmr, tmr;
    long imp, gen;
    char buf[256];
    size_t n = (size_t)(end - line) < sizeof buf - 1 ? (size_t)(end - line) : sizeof buf - 1;
    memcpy(buf, line, n);
    buf[n] = 0;
    if (buf[0] == '#' || buf[0] == 0)
        return 0;
    if (sscanf(buf, "%31s %lf %lf %lf %ld %ld", name, &s, &fmr, &tmr, &imp, &gen) != 6)
        return -1;
    swkdd_variant v;
    if (swkdd_variant_from_name(name, &v) < 0)
        return -1;
    cal_table *t = &tables[v];
    if (t->rows >= CAL_MAX_ROWS || (t->rows && s <= t->s[t->rows - 1]) || fmr < 0 || fmr > 1 ||
        tmr < 0 || tmr > 1)
        return -1;
    t->s[t->rows] = s;
    t->fmr[t->rows] = fmr;
    t->tmr[t->rows] = tmr;
    t->pairs = imp + gen;
    t->rows++;
    return 0;
}

static void load_tables(void)
{
    const char *p = swkdd_calibration_tsv, *end = swkdd_calibration_tsv_end;
    while (p < end) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        const char *stop = nl ? nl : end;
        if (parse_line(p, stop) < 0) {
            memset(tables, 0, sizeof tables);
            fprintf(stderr, "swkdd: the embedded calibration table is malformed; results "
                            "carry no calibration\n");
            return;
        }
        p = stop + 1;
    }
}

int calibration_rates(swkdd_variant v, double s, double *fmr, double *tmr)
{
    pthread_once(&loaded, load_tables);
    if ((unsigned)v >= SWKDD_VARIANT_COUNT || tables[v].rows < 2)
        return -1;
    const cal_table *t = &tables[v];
    int i = 0;
    while (i < t->rows - 2 && s > t->s[i + 1])
        i++;
    double f = (s - t->s[i]) / (t->s[i + 1] - t->s[i]);
    f = f < 0 ? 0 : f > 1 ? 1 : f;
    *fmr = t->fmr[i] + f * (t->fmr[i + 1] - t->fmr[i]);
    *tmr = t->tmr[i] + f * (t->tmr[i + 1] - t->tmr[i]);
    return 0;
}

json_t *calibration_json(swkdd_variant v, double similarity)
{
    double fmr, tmr;
    if (calibration_rates(v, similarity, &fmr, &tmr) < 0)
        return json_null();
    return json_pack("{s:f, s:f, s:I}", "impostor_rate", fmr, "genuine_rate", tmr, "pairs",
                     (json_int_t)tables[v].pairs);
}
