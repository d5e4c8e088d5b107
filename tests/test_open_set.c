/*
 * test_open_set.c — the open-set calibration and decision rule without a daemon
 * (server/open_set.h): the rule on its boundaries (a score exactly at a threshold and the
 * next double above it, a level absent, a calibration without rows), the loader's refusal
 * of every malformed table with the line named, the score-name check, CRLF files, a file
 * read from disk, and the table compiled in.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "open_set.h"
#include "verification_score.h"

#define HEAD                                                                               \
    "# an open-set table written for this test\n"                                          \
    "# score\ttest_score\n"                                                                \
    "# verify\t10\n"                                                                       \
    "# searches\tmated\t100\tnonmated\t1000\n"                                             \
    "# threshold\tfpir\tfnir\n"

/* T_match = 0.010 (the last fpir <= 0.1 %), T_possible = 0.020 (the last fpir <= 1 %). */
static const char TABLE[] = HEAD "0.005\t0\t0.30\n"
                                 "0.010\t0.001\t0.10\n"
                                 "0.015\t0.005\t0.05\n"
                                 "0.020\t0.01\t0.02\n"
                                 "0.030\t0.05\t0.01\n";

static int parse(const char *text, open_set_calibration *c, swkdd_error *e)
{
    memset(e, 0, sizeof *e);
    return open_set_parse(text, strlen(text), "t.tsv", "test_score", c, e);
}

static void expect(const open_set_calibration *c, double s, open_set_level level, double t,
                   double fpir, double fnir, const char *what)
{
    open_set_decision d = open_set_decide(c, s);
    CHECK(d.level == level, "%s: score %.17g decides %s, not %s", what, s,
          open_set_level_name(d.level) ?: "nothing", open_set_level_name(level) ?: "nothing");
    if (level != OPEN_SET_UNDECIDED)
        CHECK(d.rates.threshold == t && d.rates.fpir == fpir && d.rates.fnir == fnir,
              "%s: rates of threshold %g (fpir %g, fnir %g), want %g (%g, %g)", what,
              d.rates.threshold, d.rates.fpir, d.rates.fnir, t, fpir, fnir);
    else
        CHECK(d.reason && *d.reason, "%s: an undecided score says why", what);
}

static void check_rule(void)
{
    open_set_calibration c;
    swkdd_error e;
    CHECK(parse(TABLE, &c, &e) == 0, "the table parses: %s", e.text);
    CHECK(c.rows == 5 && c.verify == 10 && c.mated == 100 && c.nonmated == 1000 &&
              !strcmp(c.score, "test_score") && strlen(c.sha256) == 64,
          "its header: %d rows, verify %d, %ld/%ld searches, score %s", c.rows, c.verify,
          c.mated, c.nonmated, c.score);
    open_set_point m = open_set_operating_point(&c, OPEN_SET_MATCH_FPIR);
    open_set_point p = open_set_operating_point(&c, OPEN_SET_POSSIBLE_FPIR);
    CHECK(m.found && m.at.threshold == 0.010 && p.found && p.at.threshold == 0.020,
          "operating points %g and %g", m.at.threshold, p.at.threshold);
    expect(&c, 0.0, OPEN_SET_MATCH, 0.010, 0.001, 0.10, "a perfect fit");
    expect(&c, 0.010, OPEN_SET_MATCH, 0.010, 0.001, 0.10, "exactly at T_match");
    expect(&c, nextafter(0.010, 1), OPEN_SET_POSSIBLE, 0.020, 0.01, 0.02, "just above T_match");
    expect(&c, 0.015, OPEN_SET_POSSIBLE, 0.020, 0.01, 0.02, "between the two");
    expect(&c, 0.020, OPEN_SET_POSSIBLE, 0.020, 0.01, 0.02, "exactly at T_possible");
    expect(&c, nextafter(0.020, 1), OPEN_SET_NO_MATCH, 0.020, 0.01, 0.02, "just above T_possible");
    expect(&c, 5.0, OPEN_SET_NO_MATCH, 0.020, 0.01, 0.02, "far beyond every threshold");
    expect(&c, -1.0, OPEN_SET_UNDECIDED, 0, 0, 0, "nothing to score");
    expect(&c, NAN, OPEN_SET_UNDECIDED, 0, 0, 0, "a NaN score");
    open_set_free(&c);

    /* no row within 0.1 %: the match level is absent, a perfect fit is only possible */
    CHECK(parse(HEAD "0.01\t0.002\t0.1\n0.02\t0.008\t0.05\n0.03\t0.02\t0\n", &c, &e) == 0,
          "no match level: %s", e.text);
    CHECK(!open_set_operating_point(&c, OPEN_SET_MATCH_FPIR).found, "no T_match");
    expect(&c, 0.0, OPEN_SET_POSSIBLE, 0.02, 0.008, 0.05, "no match level, a perfect fit");
    expect(&c, 0.025, OPEN_SET_NO_MATCH, 0.02, 0.008, 0.05, "no match level, above T_possible");
    open_set_free(&c);

    /* no row within 1 %: no level at all */
    CHECK(parse(HEAD "0.01\t0.02\t0.1\n0.02\t0.5\t0\n", &c, &e) == 0, "no level: %s", e.text);
    open_set_decision d = open_set_decide(&c, 0.0);
    CHECK(d.level == OPEN_SET_UNDECIDED && strstr(d.reason, "1 %"),
          "no threshold within FPIR 1 %%: %s", d.reason ?: "(decided)");
    open_set_free(&c);

    /* a header-only table */
    CHECK(parse(HEAD, &c, &e) == 0 && c.rows == 0, "a table without rows loads: %s", e.text);
    d = open_set_decide(&c, 0.0);
    CHECK(d.level == OPEN_SET_UNDECIDED && strstr(d.reason, "holds no threshold"),
          "an empty calibration: %s", d.reason ?: "(decided)");
    CHECK(!open_set_operating_point(&c, OPEN_SET_POSSIBLE_FPIR).found, "and has no level");
    open_set_free(&c);
    CHECK(!strcmp(open_set_level_name(OPEN_SET_NO_MATCH), "no_match") &&
              !open_set_level_name(OPEN_SET_UNDECIDED),
          "the level names");
}

typedef struct {
    const char *text, *want; /* the error names `want` (a line, the problem) */
} bad_table;

static void check_refusals(void)
{
    static const bad_table bad[] = {
        {HEAD "0.02\t0\t0.1\n0.01\t0.001\t0.05\n", "line 7: thresholds must rise strictly"},
        {HEAD "0.02\t0\t0.1\n0.02\t0.001\t0.05\n", "line 7: thresholds must rise strictly"},
        {HEAD "0.01\t0.01\t0.1\n0.02\t0.001\t0.05\n", "line 7: fpir must not fall"},
        {HEAD "0.01\t0\t0.1\n0.02\t0.001\t0.2\n", "line 7: fnir must not rise"},
        {HEAD "0.01\t1.5\t0.1\n", "line 6: fpir and fnir are rates"},
        {HEAD "0.01\t0\t-0.1\n", "line 6: fpir and fnir are rates"},
        {HEAD "-0.01\t0\t0.1\n", "line 6: a threshold below 0"},
        {HEAD "0.01\t0\n", "line 6: expected three tab-separated numbers"},
        {HEAD "0.01\t0\t0.1\t7\n", "line 6: expected three tab-separated numbers"},
        {HEAD "0.01 0 0.1\n", "line 6: expected three tab-separated numbers"},
        {HEAD "0.01\tzero\t0.1\n", "line 6: expected three tab-separated numbers"},
        {HEAD "nan\t0\t0.1\n", "line 6: expected three tab-separated numbers"},
        {HEAD "0.01\t0\tinf\n", "line 6: expected three tab-separated numbers"},
        {HEAD "0.01\t0\t0.1x\n", "line 6: expected three tab-separated numbers"},
        {HEAD "0.01\t\t0.1\n", "line 6: expected three tab-separated numbers"},
        {"# verify\t10\n# searches\tmated\t1\tnonmated\t1\n", "missing header line \"# score"},
        {"# score\ttest_score\n# searches\tmated\t1\tnonmated\t1\n", "missing header line \"# verify"},
        {"# score\ttest_score\n# verify\t10\n", "missing header line \"# searches"},
        {"# score\ttest_score\n# verify\tten\n", "line 2: \"# verify\" needs a whole number"},
        {"# score\ttest_score\n# verify\t0\n", "line 2: \"# verify\" needs a whole number"},
        {"# score\ttest_score\n# verify\t10\n# searches\tmated\t-1\tnonmated\t5\n",
         "line 3: \"# searches\" must read"},
        {"# score\ttest_score\n# verify\t10\n# searches\t100\t1000\n", "line 3: \"# searches\" must read"},
        {"# score\t\n", "line 1: \"# score\" needs one name"},
        {"# score\ttest_score\n# verify\t10\n# searches\tmated\t0\tnonmated\t0\n0.01\t0\t0.1\n",
         "counts no mated or no non-mated search"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        open_set_calibration c;
        swkdd_error e;
        int rc = parse(bad[i].text, &c, &e);
        CHECK(rc < 0 && strstr(e.text, bad[i].want) && strstr(e.text, "t.tsv"),
              "table %zu: want an error naming \"%s\", got %d \"%s\"", i, bad[i].want, rc, e.text);
        CHECK(c.rows == 0 && c.row == NULL, "table %zu: a refused table keeps no row", i);
        open_set_free(&c);
    }
    /* a long comment is prose and kept out of the way; a long data line is refused */
    {
        char text[2048];
        memset(text, 0, sizeof text);
        char pad[700];
        memset(pad, 'x', sizeof pad - 1);
        pad[sizeof pad - 1] = 0;
        open_set_calibration c;
        swkdd_error e;
        snprintf(text, sizeof text, "# %s\n" HEAD "0.01\t0\t0.1\n", pad);
        CHECK(parse(text, &c, &e) == 0 && c.rows == 1, "a 700-byte comment line: %s", e.text);
        open_set_free(&c);
        snprintf(text, sizeof text, HEAD "0.01\t0\t0.1%s\n", pad);
        CHECK(parse(text, &c, &e) < 0 && strstr(e.text, "line 6: a line longer than 511 bytes"),
              "a 700-byte data line: %s", e.text);
        open_set_free(&c);
    }
    /* a NUL byte in a line */
    open_set_calibration c;
    swkdd_error e = {0};
    static const char nul[] = HEAD "0.01\t0\0\t0.1\n";
    CHECK(open_set_parse(nul, sizeof nul - 1, "t.tsv", "test_score", &c, &e) < 0 &&
              strstr(e.text, "line 6"),
          "a NUL byte: %s", e.text);
    open_set_free(&c);
}

static void check_score_name(void)
{
    open_set_calibration c;
    swkdd_error e = {0};
    const char *name = verification_score_name();
    char other[256];
    snprintf(other, sizeof other, "# score\tnot_%s\n# verify\t10\n# searches\tmated\t1\tnonmated\t1\n"
             "0.01\t0\t0.5\n", name);
    CHECK(open_set_parse(other, strlen(other), "t.tsv", name, &c, &e) < 0,
          "a table made for another score than this build's is refused");
    char a[128], b[128];
    snprintf(a, sizeof a, "\"not_%s\"", name);
    snprintf(b, sizeof b, "\"%s\"", name);
    CHECK(strstr(e.text, a) && strstr(e.text, b), "the error names both scores: %s", e.text);
    open_set_free(&c);
}

static void check_files(void)
{
    open_set_calibration c;
    swkdd_error e = {0};
    char path[] = "/tmp/swkdd-open-set-XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0, "a temporary file");
    if (fd < 0)
        return;
    /* CRLF line ends, as a table saved on another system has them */
    const char crlf[] = "# score\tmedian_rel\r\n# verify\t10\r\n# searches\tmated\t5\tnonmated\t50\r\n"
                        "0.01\t0\t0.2\r\n0.02\t0.02\t0\r\n";
    CHECK(write(fd, crlf, sizeof crlf - 1) == (ssize_t)(sizeof crlf - 1), "write the table");
    close(fd);
    CHECK(open_set_load(path, "median_rel", &c, &e) == 0 && c.rows == 2 && !c.embedded &&
              c.row[1].fpir == 0.02,
          "a file with CRLF line ends: %s", e.text);
    expect(&c, 0.01, OPEN_SET_MATCH, 0.01, 0, 0.2, "from the file, exactly at T_match");
    open_set_free(&c);
    unlink(path);
    CHECK(open_set_load(path, "median_rel", &c, &e) < 0 && strstr(e.text, path) &&
              strstr(e.text, "No such file"),
          "a missing file is named: %s", e.text);
    open_set_free(&c);

    /* the table compiled in: a header-only one or the benchmark's, valid either way */
    CHECK(open_set_load(NULL, verification_score_name(), &c, &e) == 0 && c.embedded &&
              !strcmp(c.score, verification_score_name()) && c.verify >= 1,
          "the built-in table loads: %s", e.text);
    open_set_free(&c);
}

int main(void)
{
    check_rule();
    check_refusals();
    check_score_name();
    check_files();
    return check_report("test_open_set");
}
