/*
 * soak.c — `make soak`: the daemon under 32 concurrent loopback clients for
 * SOAK_SECONDS (default 120), beside the hostile clients of tests/support/hostile_mix.h and a
 * well-behaved probe whose search latency (p50/p99) is reported, then the end checks
 * and the figures table (tests/support/soak.h).
 *
 * Usage: build/bench/soak [SECONDS]   (SWKDD_BIN names the daemon, default build/swkdd;
 * SOAK_SEED changes the mix; SOAK_HOSTILE=0 runs the probe without the attackers, for
 * comparison). Exits non-zero when a check failed.
 */
#include "check.h"
#include "server_harness.h"
#include "soak.h"

int main(int argc, char **argv)
{
    const char *env = getenv("SOAK_SECONDS"), *seed = getenv("SOAK_SEED");
    soak_config cfg = {.seconds = 120, .clients = 32, .per_client = 24, .seed = 20240517,
                       .check_rss = 1, .skull_path = "data/skulls/openforge_skull_b.stl",
                       .hostile = 2};
    if (argc > 1)
        cfg.seconds = atoi(argv[1]);
    else if (env && *env)
        cfg.seconds = atoi(env);
    if (seed && *seed)
        cfg.seed = strtoull(seed, NULL, 0);
    if (getenv("SOAK_HOSTILE") && !strcmp(getenv("SOAK_HOSTILE"), "0"))
        cfg.hostile = 1; /* the probe alone: its latency without the attackers */
    if (cfg.seconds < 5 || cfg.seconds > 86400) {
        fprintf(stderr, "usage: soak [SECONDS]   (5 to 86400)\n");
        return 2;
    }
#if defined(__SANITIZE_ADDRESS__)
    cfg.check_rss = 0;
#endif
    daemon_t d;
    if (daemon_init(&d, "soak") < 0)
        return 1;
    soak_run(&cfg, &d);
    if (check_failed)
        daemon_dump_log(&d);
    daemon_cleanup(&d);
    return check_report("soak");
}
