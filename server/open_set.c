/*
 * open_set.c — reading and checking the open-set calibration table (see open_set.h for
 * the format): the copy of bench/open_set.tsv compiled in, or a file given at start-up.
 * A table is taken whole or refused with an error naming the line and what is wrong in
 * it; a refused table is never partly used.
 */
#include "open_set.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "embed.h"
#include "sha256.h"

EMBED(swkdd_open_set_tsv, OPEN_SET_EMBEDDED_PATH);

enum { LINE_MAX_BYTES = 512, FILE_MAX_BYTES = 16 << 20 };

typedef struct {
    open_set_calibration *c;
    const char *source;
    int line;
    int have_score, have_verify, have_searches;
    int capacity;
    swkdd_error *e;
} parse_state;

static int fail(parse_state *p, const char *fmt, const char *detail)
{
    char what[200];
    snprintf(what, sizeof what, fmt, detail);
    if (p->line)
        return app_error_at(p->e, SWKDD_ERR_PARSE, p->line, -1,
                            "open-set calibration %s, line %d: %s", p->source, p->line, what);
    return app_error_set(p->e, SWKDD_ERR_PARSE, "open-set calibration %s: %s", p->source, what);
}

/* A whole field as a number; end is where the field stops. */
static int number(const char *s, const char *end, double *v)
{
    char buf[64], *stop;
    size_t n = (size_t)(end - s);
    if (n == 0 || n >= sizeof buf)
        return -1;
    memcpy(buf, s, n);
    buf[n] = 0;
    errno = 0;
    *v = strtod(buf, &stop);
    return *stop || errno || !isfinite(*v) ? -1 : 0;
}

static int count(const char *s, long *v)
{
    char *stop;
    errno = 0;
    *v = strtol(s, &stop, 10);
    return stop == s || *stop || errno || *v < 0 ? -1 : 0;
}

/* The value after "# KEY<TAB>" when line is that header line, else NULL. */
static const char *header_value(const char *line, const char *key)
{
    size_t n = strlen(key);
    return !strncmp(line, "# ", 2) && !strncmp(line + 2, key, n) && line[2 + n] == '\t'
               ? line + 3 + n
               : NULL;
}

/* "# score\tNAME", "# verify\tN", "# searches\tmated\tN\tnonmated\tM"; other comment
 * lines are prose. */
static int header_line(parse_state *p, const char *line)
{
    open_set_calibration *c = p->c;
    const char *v;
    char m[32], n[32];
    if ((v = header_value(line, "score"))) {
        if (!*v || strlen(v) >= sizeof c->score || strchr(v, '\t'))
            return fail(p, "\"# score\" needs one name of at most 63 characters, not \"%.80s\"", v);
        snprintf(c->score, sizeof c->score, "%s", v);
        p->have_score = 1;
    } else if ((v = header_value(line, "verify"))) {
        long k;
        if (count(v, &k) < 0 || k < 1 || k > 1000)
            return fail(p, "\"# verify\" needs a whole number of candidates (1-1000), not \"%.40s\"", v);
        c->verify = (int)k;
        p->have_verify = 1;
    } else if ((v = header_value(line, "searches"))) {
        int used = 0;
        if (sscanf(v, "mated\t%31[0-9]\tnonmated\t%31[0-9]%n", m, n, &used) != 2 || v[used] ||
            count(m, &c->mated) < 0 || count(n, &c->nonmated) < 0)
            return fail(p, "%s", "\"# searches\" must read \"# searches<TAB>mated<TAB>N<TAB>"
                                 "nonmated<TAB>M\" with whole numbers");
        p->have_searches = 1;
    }
    return 0;
}

static int check_row(parse_state *p, const open_set_row *r)
{
    const open_set_calibration *c = p->c;
    char prev[96];
    if (r->threshold < 0)
        return fail(p, "%s", "a threshold below 0 (the score is never negative)");
    if (r->fpir < 0 || r->fpir > 1 || r->fnir < 0 || r->fnir > 1)
        return fail(p, "%s", "fpir and fnir are rates and must lie in [0, 1]");
    if (!c->rows)
        return 0;
    const open_set_row *q = &c->row[c->rows - 1];
    snprintf(prev, sizeof prev, "%g after %g", r->threshold, q->threshold);
    if (r->threshold <= q->threshold)
        return fail(p, "thresholds must rise strictly (%s)", prev);
    snprintf(prev, sizeof prev, "%g after %g", r->fpir, q->fpir);
    if (r->fpir < q->fpir)
        return fail(p, "fpir must not fall as the threshold rises (%s)", prev);
    snprintf(prev, sizeof prev, "%g after %g", r->fnir, q->fnir);
    if (r->fnir > q->fnir)
        return fail(p, "fnir must not rise as the threshold rises (%s)", prev);
    return 0;
}

static int data_line(parse_state *p, const char *line)
{
    double v[3];
    const char *s = line;
    for (int i = 0; i < 3; i++) {
        const char *end = strchr(s, '\t');
        if (!end)
            end = s + strlen(s);
        if ((i < 2 && !*end) || (i == 2 && *end) || number(s, end, &v[i]) < 0)
            return fail(p, "expected three tab-separated numbers (threshold, fpir, fnir), "
                           "got \"%.80s\"", line);
        s = end + 1;
    }
    open_set_row r = {v[0], v[1], v[2]};
    if (check_row(p, &r) < 0)
        return -1;
    open_set_calibration *c = p->c;
    if (c->rows == p->capacity) {
        int cap = p->capacity ? 2 * p->capacity : 64;
        open_set_row *grown = realloc(c->row, (size_t)cap * sizeof *grown);
        if (!grown)
            return app_error_set(p->e, SWKDD_ERR_NOMEM, "out of memory (open-set calibration)");
        c->row = grown;
        p->capacity = cap;
    }
    c->row[c->rows++] = r;
    return 0;
}

static int one_line(parse_state *p, const char *s, size_t n)
{
    char line[LINE_MAX_BYTES];
    if (n && s[n - 1] == '\r')
        n--;
    if (n >= sizeof line && s[0] == '#')
        return 0; /* a long comment: prose, not a header line */
    if (n >= sizeof line)
        return fail(p, "a line longer than %s bytes", "511");
    memcpy(line, s, n);
    line[n] = 0;
    if (memchr(s, 0, n))
        return fail(p, "%s", "a NUL byte (not a text file)");
    if (!n)
        return 0;
    return line[0] == '#' ? header_line(p, line) : data_line(p, line);
}

/* What a complete table must also say: its score, its N, its counts, consistent rows. */
static int check_whole(parse_state *p, const char *score_name)
{
    const open_set_calibration *c = p->c;
    p->line = 0;
    if (!p->have_score || !p->have_verify || !p->have_searches)
        return fail(p, "missing header line \"# %s\"", !p->have_score ? "score<TAB>NAME"
                                                       : !p->have_verify ? "verify<TAB>N"
                                                       : "searches<TAB>mated<TAB>N<TAB>nonmated<TAB>M");
    if (c->rows && (!c->mated || !c->nonmated))
        return fail(p, "%s", "rates given but \"# searches\" counts no mated or no non-mated "
                             "search");
    if (strcmp(c->score, score_name)) {
        return app_error_set(p->e, SWKDD_ERR_PARSE,
                             "open-set calibration %s was made for the score \"%s\", but this "
                             "daemon verifies with \"%s\": regenerate it (make calibrate-open-set)",
                             p->source, c->score, score_name);
    }
    return 0;
}

int open_set_parse(const char *text, size_t size, const char *source, const char *score_name,
                   open_set_calibration *c, swkdd_error *e)
{
    memset(c, 0, sizeof *c);
    snprintf(c->source, sizeof c->source, "%s", source);
    parse_state p = {.c = c, .source = c->source, .e = e};
    const char *s = text, *end = text + size;
    int rc = 0;
    while (s < end && rc == 0) {
        const char *nl = memchr(s, '\n', (size_t)(end - s));
        const char *stop = nl ? nl : end;
        p.line++;
        rc = one_line(&p, s, (size_t)(stop - s));
        s = stop + 1;
    }
    if (rc == 0)
        rc = check_whole(&p, score_name);
    if (rc == 0)
        sha256_hex(text, size, c->sha256);
    if (rc < 0) {
        char keep[sizeof c->source];
        memcpy(keep, c->source, sizeof keep);
        open_set_free(c);
        memcpy(c->source, keep, sizeof keep);
    }
    return rc;
}

int open_set_load(const char *path, const char *score_name, open_set_calibration *c,
                  swkdd_error *e)
{
    if (!path || !*path) {
        int rc = open_set_parse(swkdd_open_set_tsv,
                                (size_t)(swkdd_open_set_tsv_end - swkdd_open_set_tsv),
                                OPEN_SET_EMBEDDED_PATH " (built in)", score_name, c, e);
        c->embedded = rc == 0;
        return rc;
    }
    memset(c, 0, sizeof *c);
    FILE *f = fopen(path, "rb");
    char *buf = f ? malloc(FILE_MAX_BYTES + 1) : NULL;
    size_t n = buf ? fread(buf, 1, FILE_MAX_BYTES + 1, f) : 0;
    int err = f && ferror(f), saved = errno;
    if (f)
        fclose(f);
    int rc = -1;
    if (!f)
        app_error_set(e, SWKDD_ERR_USAGE, "cannot read the open-set calibration %s: %s", path,
                      strerror(saved));
    else if (!buf)
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (open-set calibration)");
    else if (err)
        app_error_set(e, SWKDD_ERR_USAGE, "cannot read the open-set calibration %s: %s", path,
                      strerror(saved));
    else if (n > FILE_MAX_BYTES)
        app_error_set(e, SWKDD_ERR_LIMIT, "the open-set calibration %s is over %d MB", path,
                      FILE_MAX_BYTES >> 20);
    else
        rc = open_set_parse(buf, n, path, score_name, c, e);
    free(buf);
    return rc;
}

void open_set_free(open_set_calibration *c)
{
    free(c->row);
    memset(c, 0, sizeof *c);
}
