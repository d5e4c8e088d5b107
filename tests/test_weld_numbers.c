/*
 * test_weld_numbers.c — the two pieces every reader leans on: swkdd_mesh_weld (bit-exact
 * merging, -0.0 equal to +0.0, first-appearance order, idempotence, a million records)
 * and the text number parser, which must agree bit for bit with strtod on every form a
 * writer produces and refuse what is not a number.
 */
#include "mesh_io_util.h"
#include "read_internal.h"

#include <math.h>

static int same_tris(const swkdd_mesh *m, const uint32_t *want, size_t nf)
{
    return m->nf == nf && memcmp(m->tri, want, 3 * nf * sizeof *want) == 0;
}

/* ---- welding --------------------------------------------------------------------- */

static void test_weld(void)
{
    double xyz[] = {0.0, 1, 2, -0.0, 1, 2, 5, 5, 5, 0.0, 1, 2, 5, 5, 5.0000000000000009, 5, 5, 5};
    uint32_t tri[] = {0, 2, 4, 1, 3, 5};
    swkdd_mesh *m = swkdd_mesh_new(xyz, 6, tri, 2, NULL);
    CHECK(swkdd_mesh_weld(m, NULL) == 0, "weld");
    uint32_t want[] = {0, 1, 2, 0, 0, 1};
    CHECK(m->nv == 3, "-0.0 and 0.0 weld, 5 and 5+ulp do not: %zu", m->nv);
    CHECK(same_tris(m, want, 2), "first appearance order");
    CHECK(m->xyz[6] == 5 && m->xyz[8] == 5.0000000000000009, "kept coordinates");
    swkdd_mesh *again = swkdd_mesh_copy(m);
    swkdd_mesh_weld(again, NULL);
    CHECK(again->nv == m->nv && same_tris(again, m->tri, m->nf), "weld is idempotent");
    swkdd_mesh_free(again);
    swkdd_mesh_free(m);

    /* A million records, each point four times, shuffled by a fixed LCG. */
    size_t n = 1000000, distinct = n / 4;
    double *big = malloc(3 * n * sizeof *big);
    uint32_t *bt = malloc(3 * (n / 3) * sizeof *bt);
    uint64_t s = 12345;
    uint32_t *which = malloc(n * sizeof *which);
    for (size_t i = 0; i < n; i++) {
        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
        which[i] = i < distinct ? (uint32_t)i : (uint32_t)((s >> 33) % distinct);
        big[3 * i] = which[i] * 0.001;
        big[3 * i + 1] = -(double)which[i];
        big[3 * i + 2] = 1.0 / (which[i] + 1);
    }
    for (size_t i = 0; i < 3 * (n / 3); i++)
        bt[i] = (uint32_t)i;
    m = swkdd_mesh_new(big, n, bt, n / 3, NULL);
    swkdd_mesh_weld(m, NULL);
    CHECK(m->nv == distinct, "1M records weld to %zu, got %zu", distinct, m->nv);
    size_t wrong = 0;
    for (size_t i = 0; i < 3 * (n / 3); i++)
        wrong += memcmp(m->xyz + 3 * (size_t)m->tri[i], big + 3 * i, 24) != 0;
    CHECK(wrong == 0, "%zu corners moved by welding", wrong);
    swkdd_mesh_free(m);
    free(big);
    free(bt);
    free(which);
}

/* ---- the number parser ----------------------------------------------------------- */

static int parse_like_strtod(const char *text)
{
    double got, want = strtod(text, NULL);
    const char *stop;
    locale_t loc = (locale_t)0;
    int rc = rd_parse_double_range(text, text + strlen(text), &got, &stop, &loc);
    if (loc)
        freelocale(loc);
    if (rc < 0)
        return 0;
    return (isnan(want) && isnan(got)) || memcmp(&got, &want, sizeof got) == 0;
}

static void test_number_parser(void)
{
    static const char *exact[] = {
        "0", "-0", "1e22", "1e23", "9007199254740993", "9007199254740992", "4.9e-324",
        "1e-400", "1e400", "123456789012345678901234567890", ".5", "5.", "+.5e+3", "nan",
        "-inf", "Infinity", "0.1", "0.3", "2.2250738585072014e-308", "1.7976931348623157e308",
        "000000000000000000000001.5", "0.000000000000000000000000000001", "1E5", "7e-22",
        "12345678901234567", "0x1.8p1"};
    for (size_t i = 0; i < sizeof exact / sizeof exact[0]; i++)
        CHECK(parse_like_strtod(exact[i]), "\"%s\" parses like strtod", exact[i]);
    static const char *bad[] = {"1.2.3", "--1", "e5", ".", "-", "1e", "1e+", "0x", "1,5", "nanx",
                                "1d5", "+-3"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        double v;
        const char *stop;
        locale_t loc = (locale_t)0;
        CHECK(rd_parse_double_range(bad[i], bad[i] + strlen(bad[i]), &v, &stop, &loc) < 0,
              "\"%s\" is not a number", bad[i]);
        if (loc)
            freelocale(loc);
    }
    /* Random values in the shapes writers produce: %.Ng, %.Nf, %e. */
    uint64_t s = 99;
    int mismatches = 0;
    for (int i = 0; i < 30000; i++) {
        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
        double v = ldexp((double)(s >> 11), -53) * pow(10, (int)(s % 13) - 6);
        if (s & 1)
            v = -v;
        char text[64];
        int digits = 1 + (int)((s >> 20) % 17);
        if (i % 3 == 0)
            snprintf(text, sizeof text, "%.*g", digits, v);
        else if (i % 3 == 1)
            snprintf(text, sizeof text, "%.*f", digits % 10, v);
        else
            snprintf(text, sizeof text, "%.*e", digits, v);
        if (!parse_like_strtod(text) && mismatches++ < 5)
            CHECK(0, "\"%s\" parsed differently from strtod", text);
    }
    CHECK(mismatches == 0, "%d of 30000 random numbers differ from strtod", mismatches);
}

int main(void)
{
    test_weld();
    test_number_parser();
    return check_report("test_weld_numbers");
}
