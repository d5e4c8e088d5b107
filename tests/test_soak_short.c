/*
 * test_soak_short.c — the short form of `make soak` that `make test` runs: the same 32
 * clients and end checks (tests/support/soak.h) for SOAK_SECONDS (default 20; 10 under ASan,
 * where every request costs several times more and RSS is not checked).
 */
#include "check.h"
#include "server_harness.h"
#include "soak.h"

int main(void)
{
    const char *env = getenv("SOAK_SECONDS");
    soak_config cfg = {.seconds = 20, .clients = 32, .per_client = 16, .seed = 7,
                       .check_rss = 1, .skull_path = "data/skulls/openforge_skull_b.stl"};
#if defined(__SANITIZE_ADDRESS__)
    cfg.seconds = 10;
    cfg.check_rss = 0;
#endif
    if (env && atoi(env) >= 5)
        cfg.seconds = atoi(env);
    daemon_t d;
    if (daemon_init(&d, "soak-short") < 0)
        return 1;
    soak_run(&cfg, &d);
    if (check_failed)
        daemon_dump_log(&d);
    daemon_cleanup(&d);
    return check_report("test_soak_short");
}
