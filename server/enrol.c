/*
 * enrol.c — enrolling one mesh (see enrol.h).
 *
 * The duplicate check before describing only saves the computation; the UNIQUE
 * constraint on the mesh's SHA-256 decides, race-free, when the record is stored. A
 * descriptor computed elsewhere (rq->descriptor) replaces the describing step only: the
 * bytes are stored and hashed as for any other enrolment.
 */
#include "enrol.h"

#include <string.h>

#include "apperr.h"
#include "descriptor_json.h"
#include "sha256.h"

typedef struct {
    const enrol_request *rq;
    const enrol_facts *facts;
} hook_call;

static int run_hook(store_conn *c, void *ctx, const char *id, swkdd_error *e)
{
    hook_call *h = ctx;
    return h->rq->hook ? h->rq->hook(c, h->rq->hook_ctx, id, h->facts, e) : 0;
}

/* Stores the described mesh; the outcome and id in out. */
static void store_record(registry *reg, const enrol_request *rq, const swkdd_descriptor *d,
                         enrol_result *out)
{
    skull_new n;
    memset(&n, 0, sizeof n);
    make_id("sk_", n.id, sizeof n.id);
    n.source = rq->source;
    n.meta = *rq->meta;
    n.mesh_bytes = rq->bytes;
    n.mesh_size = rq->size;
    memcpy(n.mesh_sha256, out->sha, sizeof n.mesh_sha256);
    n.mesh_name = rq->name;
    swkdd_format format = swkdd_descriptor_source_format(d); /* unknown: made elsewhere */
    n.mesh_format = swkdd_format_name(format == SWKDD_FORMAT_UNKNOWN ? rq->hint : format);
    n.stats = mesh_stats_to_json(swkdd_descriptor_stats(d));
    n.timings = out->timings;
    n.descriptor = d;
    n.descriptor_origin = rq->descriptor ? rq->descriptor_origin : "computed";
    now_iso8601(n.created_at);
    enrol_facts facts = {out->sha, out->warnings, out->compute_ms, n.descriptor_origin};
    hook_call h = {rq, &facts};
    char existing[SKULL_ID_SIZE] = "";
    if (registry_enrol(reg, &n, run_hook, &h, existing, &out->error) == 0) {
        out->outcome = ENROL_STORED;
        memcpy(out->id, n.id, sizeof out->id);
    } else if (out->error.code == APP_ERR_CONFLICT) {
        out->outcome = ENROL_DUPLICATE;
        memcpy(out->id, existing, sizeof out->id);
    } else {
        out->outcome = ENROL_FAILED;
    }
    json_decref(n.stats);
}

void enrol_mesh(registry *reg, const enrol_request *rq, enrol_result *out)
{
    memset(out, 0, sizeof *out);
    if (rq->sha)
        memcpy(out->sha, rq->sha, sizeof out->sha);
    else
        sha256_hex(rq->bytes, rq->size, out->sha);
    swkdd_error ignored = {0}; /* a failed lookup is not fatal: the insert checks again */
    if (registry_find_mesh(reg, out->sha, out->id, &ignored) == 1) {
        out->outcome = ENROL_DUPLICATE;
        return;
    }
    swkdd_descriptor *mine = NULL;
    if (!rq->descriptor) {
        out->described = 1;
        out->started_ms = wall_ms();
        mine = swkdd_describe_bytes(rq->bytes, rq->size, rq->hint, rq->limits,
                                    registry_params(reg), &out->error);
        out->compute_ms = wall_ms() - out->started_ms;
        if (!mine) {
            out->outcome = ENROL_REJECTED;
            return;
        }
        out->timings = timings_json(swkdd_descriptor_timings(mine));
    } else if (registry_check_descriptor(reg, rq->descriptor, &out->error) < 0) {
        out->outcome = ENROL_REJECTED;
        return;
    }
    const swkdd_descriptor *d = mine ? mine : rq->descriptor;
    out->warnings = descriptor_warnings_json(d);
    store_record(reg, rq, d, out);
    swkdd_descriptor_free(mine);
    if (out->outcome != ENROL_STORED) {
        json_decref(out->timings);
        json_decref(out->warnings);
        out->timings = out->warnings = NULL;
    }
}

void enrol_result_free(enrol_result *r)
{
    json_decref(r->timings);
    json_decref(r->warnings);
    r->timings = r->warnings = NULL;
}
