/*
 * test_hostile_load.c — the daemon under a mix of hostile clients at once (slowloris,
 * slow bodies, oversized bodies at full speed, floods of half-open connections; see
 * tests/support/hostile_mix.h) for LOAD_SECONDS (default 20), while a well-behaved client on
 * another loopback address searches every 50 ms. Every one of its searches must be
 * answered correctly (200, the query's own record first) before a deadline of 5 s; how
 * fast is a figure printed here and reported by `make soak` (bench/soak.c), not asserted.
 * Afterwards the daemon's RSS must come back to within 50 MB of where it was before the
 * attack (not checked under ASan, whose quarantine keeps freed memory). Bounded in count
 * and time, loopback only.
 */
#include "check.h"
#include "descriptor_json.h"
#include "raw_client.h"
#include "server_harness.h"
#include "synth_descriptor.h"

#include "hostile_mix.h"

static long rss_kb(pid_t pid)
{
    char path[64], line[256];
    long kb = -1;
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, "VmRSS:", 6))
            kb = strtol(line + 6, NULL, 10);
    if (f)
        fclose(f);
    return kb;
}

/* Twenty synthetic records, and the JSON search of the first one's descriptor; first_row
 * receives the text a correct answer holds: that record ranked first. */
static char *enrol(daemon_t *d, char *first_row, size_t size)
{
    char *search = NULL;
    for (int i = 0; i < 20; i++) {
        swkdd_descriptor *desc = synth_descriptor_of(500 + (uint64_t)i);
        json_t *o = descriptor_to_json(desc, NULL, NULL, 0);
        swkdd_descriptor_free(desc);
        char *text = json_dumps(o, JSON_COMPACT);
        http_resp r;
        http_do(d, "POST", "/v1/skulls", "application/json", text, strlen(text), &r);
        CHECK(r.status == 201, "enrol record %d: %ld %.200s", i, r.status, r.body ? r.body : "");
        json_t *made = i == 0 ? json_loads(r.body ? r.body : "", 0, NULL) : NULL;
        if (i == 0)
            snprintf(first_row, size, "\"rank\":1,\"id\":\"%s\"",
                     json_string_value(json_object_get(made, "id")) ?: "?");
        json_decref(made);
        http_resp_free(&r);
        free(text);
        if (i == 0) {
            json_t *q = json_pack("{s:O, s:i}", "descriptor", o, "k", 5);
            search = json_dumps(q, JSON_COMPACT);
            json_decref(q);
        }
        json_decref(o);
    }
    return search;
}

int main(void)
{
    signal(SIGPIPE, SIG_IGN);
    const char *env = getenv("LOAD_SECONDS");
    int seconds = env && atoi(env) >= 5 ? atoi(env) : 20;
#if defined(__SANITIZE_ADDRESS__)
    seconds = seconds > 12 ? 12 : seconds;
#endif
    daemon_t d;
    if (daemon_init(&d, "hostile-load") < 0)
        return 1;
    /* the defaults, but for small upload limits (so the slow bodies meet the budget)
     * and short timeouts (so the test is quick); two workers */
    const char *args[] = {"--quiet", "--workers", "2", "--max-upload-mb", "8",
                          "--body-budget-mb", "16", "--request-timeout", "5",
                          "--header-timeout", "2", "--connection-limit", "256",
                          "--per-ip-connection-limit", "32", NULL};
    CHECK(daemon_start(&d, args) == 0, "daemon starts (%s)", d.bin);
    char first_row[128];
    char *search = d.pid ? enrol(&d, first_row, sizeof first_row) : NULL;
    hostile_mix m;
    if (search && hostile_mix_start(&m, d.port, search, first_row, 1) < 0) {
        check_skip("test_hostile_load.sources", "127.0.0.x source addresses not usable here");
        hostile_mix_stop(&m);
        hostile_mix_free(&m);
    } else if (search) {
        harness_sleep_ms(1000); /* warm: the first searches and the first attacks */
        long before = rss_kb(d.pid); /* the searches of the warm-up second count too */
        harness_sleep_ms(seconds * 1000);
        long peak = rss_kb(d.pid);
        hostile_mix_stop(&m);
        mix_latency l = hostile_mix_latency(&m);
        printf("test_hostile_load: %d s, %ld attacking connections; the well-behaved client: "
               "%zu searches, %zu unanswered, p50 %.1f ms, p99 %.1f ms, max %.1f ms (figures, "
               "not asserted)\n", seconds, atomic_load(&m.attacks), l.searches, l.unanswered,
               l.p50, l.p99, l.max);
        CHECK(l.searches > 0, "the well-behaved client searched (%zu)", l.searches);
        CHECK(l.unanswered == 0, "every search answered correctly (200, its record first) within "
              "5 s: %zu were not (%ld not connected, %ld no answer, %ld another status, last "
              "\"%s\", %ld a 200 without %s first)", l.unanswered, atomic_load(&m.no_connect),
              atomic_load(&m.no_answer), atomic_load(&m.not_200), m.last_status,
              atomic_load(&m.wrong), first_row);
        harness_sleep_ms(3000); /* the guard's drops and the lingering closes finish */
        long after = rss_kb(d.pid);
        printf("test_hostile_load: RSS %.1f MB before, %.1f MB during, %.1f MB after\n",
               before / 1024.0, peak / 1024.0, after / 1024.0);
#if !defined(__SANITIZE_ADDRESS__)
        CHECK(before > 0 && after > 0 && after <= before + 50 * 1024,
              "RSS back to within 50 MB of where it started: %.1f MB, then %.1f MB",
              before / 1024.0, after / 1024.0);
#endif
        CHECK(http_get_status(&d, "/healthz") == 200, "healthz after the attack");
        hostile_mix_free(&m);
    }
    free(search);
    if (d.pid)
        CHECK(daemon_stop(&d) == 0, "graceful stop after the attack");
    if (check_failed)
        daemon_dump_log(&d);
    daemon_cleanup(&d);
    return check_report("test_hostile_load");
}
