/*
 * test_disk_full.c — the database on a small filesystem that fills up: enrolments fail
 * with 507 "disk_full" (never a 500), the daemon keeps serving reads (records, originals,
 * searches, lists), and once space is freed writes work again. A bulk job that runs into
 * the full disk must not lose or fail its entries for good: while it waits the API and
 * /metrics call it paused (reason disk_full, since when, no ETA), through its retries;
 * it finishes once there is room again, and reports exactly what it did.
 *
 * The filesystem is an 8 MB tmpfs mounted on a temporary directory, else a 16 MB ext4
 * image on a loop device; the space is taken by a filler file beside the database, which
 * the test shrinks or deletes to free it. Without permission to mount (not root, no
 * loop devices) the test says so and reports itself skipped, not passed. The mount is
 * undone on every exit path (atexit, and SIGINT/SIGTERM). DISK_FULL_FS=loop skips tmpfs.
 */
#include <signal.h>
#include <sys/mount.h>
#include <sys/statvfs.h>

#include "archive_builder.h"
#include "check.h"
#include "db_verify.h"
#include "descriptor_json.h"
#include "meshgen.h"
#include "server_harness.h"
#include "synth_descriptor.h"

static daemon_t D;
static char mnt[280], filler[300], image[300];
static int mounted, looped;

static void unmount_all(void)
{
    if (D.pid)
        daemon_kill9(&D);
    if (mounted && umount(mnt) != 0)
        umount2(mnt, MNT_DETACH); /* lazily, rather than leave it */
    mounted = 0;
    if (looped)
        unlink(image);
    looped = 0;
}

static void on_signal(int sig)
{
    (void)sig;
    exit(2); /* runs unmount_all */
}

/* 1 mounted tmpfs, 2 mounted a loop image, 0 not permitted here. */
static int mount_small_fs(void)
{
    snprintf(mnt, sizeof mnt, "%s/fs", D.dir);
    snprintf(image, sizeof image, "%s/fs.img", D.dir);
    if (mkdir(mnt, 0700) != 0)
        return 0;
    const char *want = getenv("DISK_FULL_FS"); /* "loop" tries only the loop device */
    if (!(want && !strcmp(want, "loop"))) {
        if (mount("tmpfs", mnt, "tmpfs", MS_NOSUID | MS_NODEV, "size=8m,mode=0700") == 0)
            return mounted = 1;
        printf("  tmpfs mount failed (%s); trying a loop device\n", strerror(errno));
    }
    char cmd[1600];
    snprintf(cmd, sizeof cmd, "truncate -s 16M '%s' && mkfs.ext4 -q -F '%s' >/dev/null 2>&1 && "
             "mount -o loop '%s' '%s' 2>/dev/null", image, image, image, mnt);
    looped = 1;
    if (system(cmd) == 0) {
        mounted = 1;
        return 2;
    }
    return 0;
}

static long free_bytes(void)
{
    struct statvfs v;
    return statvfs(mnt, &v) == 0 ? (long)(v.f_bavail * v.f_frsize) : -1;
}

/* The filler file takes all free space but `leave` bytes. */
static void fill(long leave)
{
    int fd = open(filler, O_WRONLY | O_CREAT | O_APPEND, 0600);
    static char chunk[65536];
    memset(chunk, 0xA5, sizeof chunk);
    for (int i = 0; i < 100000 && fd >= 0; i++)
        if (write(fd, chunk, sizeof chunk) <= 0)
            break; /* ENOSPC */
    if (fd >= 0) {
        off_t size = lseek(fd, 0, SEEK_END);
        if (ftruncate(fd, size > leave ? size - leave : 0) != 0)
            perror("ftruncate filler");
        fsync(fd);
        close(fd);
    }
}

static char *descriptor_body(uint64_t seed, int as_query)
{
    swkdd_descriptor *d = synth_descriptor_of(seed);
    json_t *o = descriptor_to_json(d, NULL, NULL, 0);
    swkdd_descriptor_free(d);
    if (as_query)
        o = json_pack("{s:o, s:i}", "descriptor", o, "k", 3);
    char *text = json_dumps(o, JSON_COMPACT);
    json_decref(o);
    return text;
}

static const char *code_of(const http_resp *r)
{
    static char buf[64];
    return resp_error_code(r, buf, sizeof buf);
}

/* Enrols a descriptor; the status, and the id into id when 201. */
static long enrol_descriptor(uint64_t seed, char id[SKULL_ID_SIZE], http_resp *r)
{
    char *body = descriptor_body(seed, 0);
    http_do(&D, "POST", "/v1/skulls", "application/json", body, strlen(body), r);
    free(body);
    json_t *j = resp_json(r);
    snprintf(id, SKULL_ID_SIZE, "%s", r->status == 201 ? json_string_value(json_object_get(j, "id")) ?: "" : "");
    json_decref(j);
    return r->status;
}

static long enrol_mesh(uint64_t seed, char id[SKULL_ID_SIZE], http_resp *r)
{
    size_t n;
    char *body = meshgen_sphere_obj(3, seed, &n);
    http_do(&D, "POST", "/v1/skulls?name=s.obj", "model/obj", body, n, r);
    free(body);
    json_t *j = resp_json(r);
    snprintf(id, SKULL_ID_SIZE, "%s", r->status == 201 ? json_string_value(json_object_get(j, "id")) ?: "" : "");
    json_decref(j);
    return r->status;
}

enum { BASE_DESC = 4, BASE_MESH = 2 };
static char base_id[BASE_DESC + BASE_MESH][SKULL_ID_SIZE];

/* Every read the daemon offers still answers correctly. */
static void check_reads(const char *when)
{
    http_resp r;
    CHECK(http_get_status(&D, "/readyz") == 200, "%s: readyz", when);
    for (int i = 0; i < BASE_DESC + BASE_MESH; i++) {
        char path[96];
        snprintf(path, sizeof path, "/v1/skulls/%s", base_id[i]);
        http_do(&D, "GET", path, NULL, NULL, 0, &r);
        CHECK(r.status == 200, "%s: GET %s: %ld", when, base_id[i], r.status);
        http_resp_free(&r);
        if (i >= BASE_DESC) {
            size_t n;
            char *bytes = meshgen_sphere_obj(3, 100 + (uint64_t)i, &n);
            snprintf(path, sizeof path, "/v1/skulls/%s/mesh", base_id[i]);
            http_do(&D, "GET", path, NULL, NULL, 0, &r);
            CHECK(r.status == 200 && r.len == n && !memcmp(r.body, bytes, n),
                  "%s: original of %s byte for byte: %ld", when, base_id[i], r.status);
            http_resp_free(&r);
            free(bytes);
        }
    }
    char *q = descriptor_body(1, 1); /* base descriptor 0's seed */
    http_do(&D, "POST", "/v1/search", "application/json", q, strlen(q), &r);
    json_t *j = resp_json(&r);
    const char *first = json_string_value(json_object_get(json_array_get(json_object_get(j, "results"), 0), "id"));
    CHECK(r.status == 200 && first && !strcmp(first, base_id[0]),
          "%s: search by descriptor ranks the record first: %ld %.200s", when, r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    free(q);
    char body[96];
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 3}", base_id[1]);
    CHECK(http_do(&D, "POST", "/v1/search", "application/json", body, strlen(body), &r) == 200,
          "%s: search by id: %ld", when, r.status);
    http_resp_free(&r);
    http_do(&D, "GET", "/v1/skulls?limit=5", NULL, NULL, 0, &r);
    j = resp_json(&r);
    CHECK(r.status == 200 && json_integer_value(json_object_get(j, "total")) >= BASE_DESC + BASE_MESH,
          "%s: list: %ld", when, r.status);
    json_decref(j);
    http_resp_free(&r);
}

/* Descriptors until the disk is full: returns the 507 count (0 when none came). */
static int fill_with_enrolments(uint64_t first_seed, int *stored)
{
    http_resp r;
    char id[SKULL_ID_SIZE];
    int full = 0, other = 0;
    *stored = 0;
    for (int i = 0; i < 3000 && !full; i++) {
        long s = enrol_descriptor(first_seed + (uint64_t)i, id, &r);
        if (s == 201)
            (*stored)++;
        else if (s == 507 && !strcmp(code_of(&r), "disk_full"))
            full++;
        else if (!other++)
            CHECK(0, "filling: enrolment answered %ld %.300s", s, r.body ? r.body : "");
        http_resp_free(&r);
    }
    return full;
}

/* How many times the daemon has logged msg (a quoted JSON string). */
static int log_lines(const char *msg)
{
    size_t n, k = strlen(msg);
    char *log = read_file(D.log, &n);
    int count = 0;
    for (const char *p = log; p && (p = memmem(p, n - (size_t)(p - log), msg, k)); p += k)
        count++;
    free(log);
    return count;
}

/* "job paused" is logged once per pause, not once per retry. */
static int pause_lines(void) { return log_lines("\"job paused\""); }

static json_t *get_json(const char *path)
{
    http_resp r;
    http_do(&D, "GET", path, NULL, NULL, 0, &r);
    json_t *j = r.status == 200 ? resp_json(&r) : NULL;
    http_resp_free(&r);
    return j;
}

static const char *field(json_t *o, const char *key)
{
    return json_string_value(json_object_get(o, key)) ?: "";
}

/* The gauge's value in /metrics, -1 when it is missing. */
static double metric(const char *name)
{
    http_resp r;
    http_do(&D, "GET", "/metrics", NULL, NULL, 0, &r);
    char key[96];
    snprintf(key, sizeof key, "\n%s ", name);
    const char *at = r.status == 200 && r.body ? strstr(r.body, key) : NULL;
    double v = at ? strtod(at + strlen(key), NULL) : -1;
    http_resp_free(&r);
    return v;
}

/* The paused job as GET /v1/jobs/{id} and GET /v1/jobs show it; its paused_at into since. */
static void check_paused(const char *path, const char *when, char since[TIME_SIZE])
{
    json_t *j = get_json(path);
    char *text = j ? json_dumps(j, JSON_COMPACT) : NULL;
    CHECK(!strcmp(field(j, "status"), "paused") && !strcmp(field(j, "paused_reason"), "disk_full") &&
              strstr(field(j, "paused_detail"), "full") && strlen(field(j, "paused_at")) >= 20,
          "%s: the job is reported paused, reason disk_full, with detail and time: %.500s", when,
          text ? text : "(no answer)");
    CHECK(j && json_is_null(json_object_get(j, "eta_s")) && json_is_null(json_object_get(j, "rate_per_s")),
          "%s: a paused job has no rate or ETA", when);
    CHECK(json_integer_value(json_object_get(j, "pending")) > 0 && json_integer_value(json_object_get(j, "failed")) == 0,
          "%s: its entries wait as pending, none failed", when);
    snprintf(since, TIME_SIZE, "%s", field(j, "paused_at"));
    free(text);
    json_decref(j);
    json_t *list = get_json("/v1/jobs");
    json_t *first = json_array_get(json_object_get(list, "jobs"), 0); /* newest first */
    CHECK(!strcmp(field(first, "status"), "paused") && !strcmp(field(first, "paused_reason"), "disk_full"),
          "%s: the job list says paused too", when);
    json_decref(list);
    CHECK(metric("swkdd_jobs_paused") == 1, "%s: /metrics swkdd_jobs_paused 1", when);
}

/* After space is freed: the job goes on by itself to "done", and once it is reported
 * anything but paused it is never paused again (the disk has room now). */
static json_t *wait_done(const char *path, int *repaused)
{
    json_t *st = NULL;
    int moved_on = 0;
    *repaused = 0;
    for (int i = 0; i < 3600; i++) { /* up to 180 s (sanitizer builds are slow) */
        json_decref(st);
        st = get_json(path);
        const char *status = field(st, "status");
        if (strcmp(status, "paused"))
            moved_on = 1;
        else if (moved_on)
            (*repaused)++;
        if (!strcmp(status, "done"))
            break;
        harness_sleep_ms(50);
    }
    return st;
}

/* A bulk job that meets the full disk is reported paused while it waits, and finishes
 * once space is back, every entry done. */
static void job_on_full_disk(void)
{
    enum { ENTRIES = 8 };
    arc_entry en[ENTRIES];
    char *b[ENTRIES], names[ENTRIES][24];
    size_t s[ENTRIES], asize;
    for (int i = 0; i < ENTRIES; i++) {
        b[i] = meshgen_sphere_obj(4, 7000 + (uint64_t)i, &s[i]);
        snprintf(names[i], sizeof names[i], "e%02d.obj", i);
        en[i] = (arc_entry){names[i], b[i], s[i], 0};
    }
    char *a = arc_build(en, ENTRIES, 0, &asize);
    fill((long)asize * 3); /* room for the job, then for a few of its entries */
    http_resp r;
    http_do(&D, "POST", "/v1/jobs", "application/gzip", a, asize, &r);
    json_t *j = resp_json(&r);
    char path[96];
    snprintf(path, sizeof path, "/v1/jobs/%s", json_string_value(json_object_get(j, "id")) ?: "none");
    CHECK(r.status == 202, "job accepted with room for its archive: %ld %.200s", r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    int paused = 0;
    for (int i = 0; i < 1200 && !paused; i++) { /* until it runs into the full disk, <= 120 s */
        paused = pause_lines() > 0;
        if (!paused)
            harness_sleep_ms(100);
    }
    CHECK(paused, "the job runs into the full disk and pauses (log: \"job paused\")");
    CHECK(http_get_status(&D, "/readyz") == 200, "a job on a full disk leaves the daemon serving");
    j = get_json(path);
    printf("  job on the full disk, paused: status %s (%s), %lld done, %lld pending, %lld failed "
           "(archive %zu bytes, %ld KB free)\n", field(j, "status"), field(j, "paused_reason"),
           json_integer_value(json_object_get(j, "done")), json_integer_value(json_object_get(j, "pending")),
           json_integer_value(json_object_get(j, "failed")), asize, free_bytes() / 1024);
    long long done_before = json_integer_value(json_object_get(j, "done"));
    json_decref(j);
    char since[TIME_SIZE], since2[TIME_SIZE];
    check_paused(path, "paused", since);
    int retries = log_lines("\"retrying a paused job\"");
    for (int i = 0; i < 400 && log_lines("\"retrying a paused job\"") == retries; i++)
        harness_sleep_ms(50); /* its retry, 5 s later */
    CHECK(log_lines("\"retrying a paused job\"") > retries,
          "the paused job is retried on the still-full disk");
    harness_sleep_ms(500); /* the retry's run into the full disk */
    j = get_json(path);
    int progressed = json_integer_value(json_object_get(j, "done")) != done_before;
    json_decref(j);
    /* A retry that stores an entry (SQLite can find a freed page) ends that pause; the
     * next full write is a new pause, logged once more. Without progress: one line. */
    CHECK(pause_lines() == 1 || (progressed && pause_lines() == 2),
          "the pause is logged once, not again at each retry (%d lines, progressed %d)",
          pause_lines(), progressed);
    check_paused(path, "after a retry on the full disk", since2);
    CHECK(progressed || !strcmp(since, since2), "a retry keeps the time it paused (%s, then %s)", since, since2);
    unlink(filler);
    int repaused;
    json_t *st = wait_done(path, &repaused);
    char *text = json_dumps(st, JSON_COMPACT);
    CHECK(!strcmp(field(st, "status"), "done") && json_integer_value(json_object_get(st, "done")) == ENTRIES,
          "the job finishes after space is freed, all %d entries enrolled: %.400s", ENTRIES,
          text ? text : "");
    CHECK(st && json_is_null(json_object_get(st, "paused_reason")) && json_is_null(json_object_get(st, "paused_at")),
          "a finished job has no pause: %.400s", text ? text : "");
    CHECK(repaused == 0, "once it moves on with room, it is not reported paused again (%d times)", repaused);
    CHECK(metric("swkdd_jobs_paused") == 0, "/metrics swkdd_jobs_paused 0 after it ends");
    free(text);
    json_decref(st);
    free(a);
    for (int i = 0; i < ENTRIES; i++)
        free(b[i]);
}

int main(void)
{
    if (daemon_init(&D, "diskfull") < 0)
        return 1;
    atexit(unmount_all);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    int how = mount_small_fs();
    if (!how) {
        check_skip("test_disk_full.mount", "cannot mount a small filesystem here (needs root "
                   "for tmpfs, or loop devices): full-disk behaviour NOT tested");
        daemon_cleanup(&D);
        return check_report("test_disk_full");
    }
    printf("  database on a %s of %ld KB\n", how == 1 ? "tmpfs" : "loop-mounted ext4", free_bytes() / 1024);
    snprintf(D.db, sizeof D.db, "%s/swkdd.db", mnt);
    snprintf(filler, sizeof filler, "%s/filler", mnt);
    const char *args[] = {"--quiet", "--workers", "2", NULL};
    CHECK(daemon_start(&D, args) == 0, "the daemon starts on the small filesystem");
    if (!D.pid) {
        daemon_dump_log(&D);
        unmount_all();
        daemon_cleanup(&D);
        return check_report("test_disk_full");
    }
    http_resp r;
    for (int i = 0; i < BASE_DESC + BASE_MESH; i++) {
        long s = i < BASE_DESC ? enrol_descriptor((uint64_t)i + 1, base_id[i], &r)
                               : enrol_mesh(100 + (uint64_t)i, base_id[i], &r);
        CHECK(s == 201, "baseline enrolment %d: %ld", i, s);
        http_resp_free(&r);
    }
    check_reads("before the disk fills");

    fill(512 * 1024);
    long room = free_bytes();
    int stored = 0, full = fill_with_enrolments(1000, &stored);
    printf("  %ld KB left beside the filler: %d more descriptors fitted before the first 507\n",
           room / 1024, stored);
    CHECK(full > 0, "enrolment on a full disk answers 507 disk_full (after %d more fitted)", stored);
    char id[SKULL_ID_SIZE];
    enrol_mesh(555, id, &r);
    CHECK(r.status == 507 && !strcmp(code_of(&r), "disk_full"),
          "mesh enrolment on a full disk: 507 disk_full: %ld %.200s", r.status, r.body ? r.body : "");
    http_resp_free(&r);
    char patch[] = "{\"notes\": \"written while the disk is full\"}", path[96];
    snprintf(path, sizeof path, "/v1/skulls/%s", base_id[0]);
    http_do(&D, "PATCH", path, "application/json", patch, strlen(patch), &r);
    CHECK(r.status == 200 || (r.status == 507 && !strcmp(code_of(&r), "disk_full")),
          "patch on a full disk: 200 or 507, never a 500: %ld", r.status);
    http_resp_free(&r);
    check_reads("with the disk full");

    unlink(filler);
    CHECK(enrol_descriptor(99999, id, &r) == 201, "descriptor enrolment after space is freed: %ld", r.status);
    http_resp_free(&r);
    CHECK(enrol_mesh(556, id, &r) == 201, "mesh enrolment after space is freed: %ld %.200s", r.status,
          r.body ? r.body : "");
    http_resp_free(&r);
    check_reads("after space is freed");

    job_on_full_disk();
    unlink(filler);
    CHECK(daemon_stop(&D) == 0, "graceful stop");
    sqlite3 *db = dbv_open(D.db);
    if (db) {
        dbv_check_all(db, "after the full disk");
        int missing = 0;
        for (int i = 0; i < BASE_DESC + BASE_MESH; i++)
            missing += dbv_has(db, base_id[i]) != 1;
        CHECK(missing == 0, "%d baseline records missing", missing);
        CHECK(dbv_scalar(db, "SELECT count(*) FROM job_entries WHERE status != 'done'") == 0,
              "no job entry left pending or failed");
        sqlite3_close(db);
    }
    if (check_failed)
        daemon_dump_log(&D);
    unmount_all();
    daemon_cleanup(&D);
    return check_report("test_disk_full");
}
