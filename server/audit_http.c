/*
 * audit_http.c — the audit row of every audited HTTP request (the routes of AUDITED
 * below), declared in auth.h beside the access control.
 *
 * A change (enrol, patch, delete, job create/cancel, key change) writes its row inside
 * its own transaction and marks the request; the answering callback then makes a row
 * for everything else an audited route answers: reads (search, compare, export) and
 * refused or failed attempts (403, 404, 409, 422, ...). Those go to the audit queue
 * (audit_queue.h), which writes them in batches milliseconds later, or with --audit-sync
 * straight away, before the answer is sent.
 * 401s are not audited: the caller is unknown, and an unauthenticated client must not be
 * able to grow a table nobody may prune; they are in the request log. Nor are 503s
 * (back-pressure, shutdown): nothing was done or shown, and under overload the audit
 * must not add to the load.
 *
 * The client is http_client: behind a --trusted-proxy the address the proxy forwarded,
 * with the proxy (or why its X-Forwarded-For was refused) going into the row's detail.
 *
 * If a read's row cannot be written (a full disk), the read is answered all the same —
 * the daemon keeps serving reads on a full disk — and the row goes to the log at error
 * level, whole, so the trail is kept there.
 */
#include "auth.h"

#include <stdio.h>
#include <string.h>

#include "apperr.h"
#include "audit_queue.h"
#include "routes.h"

static const struct {
    const char *route, *action;
} AUDITED[] = {
    {"skulls_create", "enrol"},   {"skulls_patch", "patch"},   {"skulls_delete", "delete"},
    {"search", "search"},         {"compare", "compare"},      {"skulls_mesh", "export"},
    {"jobs_create", "job_create"}, {"jobs_delete", "job_cancel"}, {"keys_create", "key_create"},
    {"keys_revoke", "key_revoke"}, {"estimate", "estimate"}, {"models_train", "model_train"},
};

static const char *action_of(const char *route)
{
    for (size_t i = 0; route && i < sizeof AUDITED / sizeof AUDITED[0]; i++)
        if (!strcmp(AUDITED[i].route, route))
            return AUDITED[i].action;
    return NULL;
}

/* Printable ASCII as is; other bytes become '?' unless the whole text is UTF-8. */
static void clean_text(const char *in, char *out, size_t size)
{
    json_t *probe = json_string(in);
    int utf8 = probe != NULL;
    json_decref(probe);
    size_t n = 0;
    for (const char *p = in; *p && n + 1 < size; p++) {
        unsigned char c = (unsigned char)*p;
        out[n++] = c < 0x20 || c == 0x7f || (c >= 0x80 && !utf8) ? '?' : (char)c;
    }
    out[n] = 0;
    for (int k = 0; k < 3 && n; k++) { /* a UTF-8 character cut at the end */
        json_t *j = json_string(out);
        if (j) {
            json_decref(j);
            break;
        }
        out[--n] = 0;
    }
}

void request_audit_init(request_audit *ra, http_request *r, const char *action, int status,
                        const char *case_number)
{
    memset(ra, 0, sizeof *ra);
    const char *given = http_header(r, "X-Case-Number");
    if (given && *given)
        case_number = given;
    if (case_number)
        clean_text(case_number, ra->case_number, sizeof ra->case_number);
    ra->a.key_name = http_principal(r) ? http_principal(r) : "?";
    ra->a.client = http_client(r);
    ra->a.proxy = http_proxy(r);
    ra->a.forwarded = http_forwarded_refused(r);
    ra->a.request_id = http_request_id(r);
    ra->a.action = action;
    ra->a.case_number = ra->case_number[0] ? ra->case_number : NULL;
    ra->a.status = status;
}

void request_audit_written(http_request *r)
{
    http_audit_set(r, "written", json_true());
}

/* The route's {id} as a target: skull and job ids as they are, key names as key:NAME. */
static void param_target(http_request *r, const char *action, char *out, size_t size)
{
    const char *p = http_param(r);
    out[0] = 0;
    if (p && !strcmp(action, "key_revoke") && apikey_name_check(p, NULL) == 0)
        snprintf(out, size, "key:%s", p);
    else if (p && id_valid(p))
        snprintf(out, size, "%s", p);
}

void auth_answering(void *srv, http_request *r)
{
    server *s = srv;
    const char *action = action_of(http_route_name(r));
    if (!action || !http_principal(r) || json_is_true(http_audit_get(r, "written")) ||
        http_status(r) == 503) /* busy or stopping: nothing was done or shown, try again */
        return;
    request_audit ra;
    const json_t *cn = http_audit_get(r, "case_number");
    request_audit_init(&ra, r, action, http_status(r), json_string_value(cn));
    char param[96];
    param_target(r, action, param, sizeof param);
    if (param[0])
        ra.a.targets[ra.a.ntargets++] = param;
    size_t i;
    json_t *t;
    json_array_foreach(http_audit_get(r, "targets"), i, t)
        if (json_string_value(t) && ra.a.ntargets < AUDIT_TARGETS_MAX)
            ra.a.targets[ra.a.ntargets++] = json_string_value(t);
    ra.a.query_sha256 = json_string_value(http_audit_get(r, "query_sha256"));
    ra.a.top_ids = http_audit_get(r, "top_ids");
    ra.a.mesh_sha256 = json_string_value(http_audit_get(r, "mesh_sha256"));
    ra.a.warnings = http_audit_get(r, "warnings");
    ra.a.detail = http_audit_get(r, "detail");
    swkdd_error e = {0};
    if (s->audit)
        audit_queue_push(s->audit, &ra.a);
    else if (audit_append(registry_store(s->reg), &ra.a, &e) < 0)
        audit_log_unwritten(s->log, &ra.a, e.text);
}
