/*
 * test_server_oom.c — the real daemon under an address-space limit: an enrolment that
 * runs out of memory is refused, never a crash, and nothing is stored twice or half.
 *
 * The daemon starts without OMP_THREAD_LIMIT in its environment, as a user would start
 * it, with two workers; it must re-execute itself with OMP_THREAD_LIMIT=1 (threads.h:
 * libgomp exits the process when it cannot create CHOLMOD's threads, which took the
 * daemon down the first time a worker factorised under memory pressure). Then the same
 * 164k-vertex sphere is enrolled under soft RLIMIT_AS limits from the daemon's size at
 * start-up upwards (prlimit on its pid), so that the failure lands in a different stage
 * each time: reading, simplification, fairing, the eigensolver, the store, the answer;
 * a try that stored it is deleted, so that the next one enrols it again. After
 * every try the daemon must be alive and answer; the answer must be 201, 409 (an
 * earlier try stored it but its answer was lost), 503 out_of_memory, or none within 20 s
 * (OpenBLAS retries its buffer allocation rather than failing, so such a try waits for
 * memory, and completes once the limit is lifted). At the end, without a limit, the mesh
 * is enrolled or found, exactly once.
 *
 * Skipped under ASan, which needs an unlimited address space for its shadow memory.
 */
#include <sys/resource.h>

#include "check.h"
#include "meshgen.h"
#include "server_harness.h"

#if defined(__SANITIZE_ADDRESS__)
int main(void)
{
    check_skip("test_server_oom.asan", "not under AddressSanitizer (it needs an unlimited "
               "address space)");
    return check_report("test_server_oom");
}
#else

static daemon_t D;

static long vm_size_kb(pid_t pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    long kb = -1;
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, "VmSize: %ld kB", &kb) == 1)
            break;
    if (f)
        fclose(f);
    return kb;
}

static int has_thread_limit(pid_t pid)
{
    char path[64];
    snprintf(path, sizeof path, "/proc/%d/environ", (int)pid);
    FILE *f = fopen(path, "r"); /* /proc files have no size: read, do not stat */
    char env[65536];
    size_t n = f ? fread(env, 1, sizeof env - 1, f) : 0;
    if (f)
        fclose(f);
    env[n] = 0;
    int found = 0;
    for (size_t i = 0; i < n; i += strlen(env + i) + 1)
        found |= !strcmp(env + i, "OMP_THREAD_LIMIT=1");
    return found;
}

static int set_soft_limit(pid_t pid, rlim_t bytes)
{
    struct rlimit r = {bytes, RLIM_INFINITY};
    return prlimit(pid, RLIMIT_AS, &r, NULL);
}

static int alive(void)
{
    int status;
    return D.pid && waitpid(D.pid, &status, WNOHANG) == 0 && kill(D.pid, 0) == 0;
}

/* An enrolment with a 20 s limit: OpenBLAS blocks, retrying its buffer allocation, when
 * memory runs out inside it, so such a try is answered only once the limit is lifted. */
static long enrol(const char *body, size_t size, http_resp *r)
{
    struct curl_slist *h = curl_slist_append(NULL, "Content-Type: model/obj");
    CURL *c = harness_handle(&D, "POST", "/v1/skulls?label=sphere", r, &h);
    curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
    curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)size);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, 20L);
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r->status);
    curl_easy_cleanup(c);
    curl_slist_free_all(h);
    return r->status;
}

static json_int_t total_enrolled(void)
{
    json_t *j = http_get_json(&D, "/v1/skulls?limit=10");
    json_int_t n = json_integer_value(json_object_get(j, "total"));
    json_decref(j);
    return j ? n : -1;
}

/* Deletes the stored sphere (1 if there was one), so that the next limit enrols it afresh:
 * otherwise every try after the first stored one is a 409 and tests nothing. */
static int forget_enrolled(void)
{
    json_t *j = http_get_json(&D, "/v1/skulls?limit=10");
    const char *id =
        json_string_value(json_object_get(json_array_get(json_object_get(j, "skulls"), 0), "id"));
    char path[128];
    snprintf(path, sizeof path, "/v1/skulls/%s", id ? id : "");
    http_resp r;
    long status = id ? http_do(&D, "DELETE", path, NULL, NULL, 0, &r) : 0;
    if (id)
        http_resp_free(&r);
    json_decref(j);
    CHECK(!id || status == 204 || status == 200, "delete the stored sphere: %ld", status);
    return id != NULL;
}

static void sweep(const char *body, size_t size)
{
    long base_kb = vm_size_kb(D.pid);
    CHECK(base_kb > 0, "the daemon's VmSize");
    int refused = 0, stored = 0;
    for (long extra_mb = 0; base_kb > 0 && extra_mb <= 640 && alive(); extra_mb += 40) {
        CHECK(set_soft_limit(D.pid, (rlim_t)(base_kb * 1024L + extra_mb * 1048576L)) == 0,
              "prlimit: %s", strerror(errno));
        http_resp r;
        long status = enrol(body, size, &r);
        char code[64];
        resp_error_code(&r, code, sizeof code);
        set_soft_limit(D.pid, RLIM_INFINITY); /* before asking anything else */
        CHECK(alive(), "+%ld MB: the daemon died (answer %ld)", extra_mb, status);
        CHECK(status == 0 || status == 201 || status == 409 ||
                  (status == 503 && !strcmp(code, "out_of_memory")),
              "+%ld MB: answer %ld %s", extra_mb, status, code);
        refused += status == 503;
        stored += status == 201;
        if (status == 0) /* a blocked try goes on now that the limit is lifted */
            for (int i = 0; i < 600 && total_enrolled() == 0 && alive(); i++)
                harness_sleep_ms(100);
        CHECK(alive() && http_get_status(&D, "/readyz") == 200,
              "+%ld MB: the daemon does not answer after the try", extra_mb);
        json_int_t n = total_enrolled();
        CHECK(n == 0 || n == 1, "+%ld MB: %lld records of one mesh", extra_mb, (long long)n);
        http_resp_free(&r);
        if (n == 1 && extra_mb + 40 <= 640)
            forget_enrolled();
    }
    printf("test_server_oom: base %ld MB, %d tries refused, %d stored\n", base_kb / 1024,
           refused, stored);
    CHECK(refused > 0, "some tries ran out of memory (else the limits test nothing)");
}

int main(void)
{
    unsetenv("OMP_THREAD_LIMIT"); /* as a user starts it: the daemon must set it itself */
    size_t size = 0;
    char *body = meshgen_obj_text(meshgen_icosphere(7), &size);
    CHECK(body != NULL, "the sphere");
    const char *extra[] = {"--workers", "2", "--quiet", NULL};
    if (!body || daemon_init(&D, "oom") < 0 || daemon_start(&D, extra) < 0) {
        CHECK(0, "the daemon did not start");
        daemon_dump_log(&D);
        daemon_cleanup(&D);
        free(body);
        return check_report("test_server_oom");
    }
    CHECK(has_thread_limit(D.pid), "the daemon re-executed itself with OMP_THREAD_LIMIT=1");
    sweep(body, size);
    if (alive()) {
        http_resp r;
        long status = http_do(&D, "POST", "/v1/skulls?label=sphere", "model/obj", body, size, &r);
        CHECK(status == 201 || status == 409, "without a limit: answer %ld", status);
        http_resp_free(&r);
        CHECK(total_enrolled() == 1, "the mesh is enrolled exactly once");
        CHECK(daemon_stop(&D) == 0, "a clean stop");
    }
    if (check_failed)
        daemon_dump_log(&D);
    daemon_cleanup(&D);
    free(body);
    return check_report("test_server_oom");
}
#endif
