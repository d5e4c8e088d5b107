/*
 * routes_whoami.c — GET /v1/whoami: the caller's key name and role, and what that role
 * may do, so that a client (the intranet page) can show who is signed in and offer
 * only what the key is allowed. Any valid key may ask; nothing is audited (it reads no
 * record).
 */
#include "routes.h"

#include <string.h>

#include "apikeys.h"

http_result route_whoami(void *ctx, http_request *r)
{
    (void)ctx;
    swkdd_error e = {0};
    if (query_check(r, NULL, NULL, &e) < 0) {
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    int role = http_principal_role(r);
    const char *name = http_principal(r);
    http_json(r, 200,
              json_pack("{s:s, s:s, s:b, s:{s:b, s:b, s:b, s:b, s:b, s:b, s:b}}", "name",
                        name ? name : "anonymous", "role", api_role_name(role), "anonymous",
                        !name || !strcmp(name, "anonymous"), "may", "read", role >= ROLE_READER,
                        "search", role >= ROLE_READER, "enrol", role >= ROLE_WRITER, "edit",
                        role >= ROLE_WRITER, "jobs", role >= ROLE_WRITER, "delete",
                        role >= ROLE_ADMIN, "audit", role >= ROLE_ADMIN));
    return HTTP_DONE;
}
