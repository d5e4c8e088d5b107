/*
 * distractors.h — the padded gallery of bench_accuracy (--distractors N): N synthetic
 * skulls, each a smooth random deformation of one of the shared skulls, sized like the
 * differences between two people's skulls (docs/benchmarks.md "Open-set decisions"), and
 * their descriptors, cached on disk so that a second run describes nothing.
 *
 * Distractor j deforms source j % nsources with seed DISTRACTOR_SEED0 + j: every vertex x
 * moves along the direction from the source's centroid by a sum of 24 Gaussian bumps
 * a_i exp(-|x - c_i|^2 / (2 s_i^2)) (centres on the surface, widths 0.3-0.6 of the RMS
 * radius, signed amplitudes, the whole scaled to an RMS displacement drawn per
 * distractor), then it is stretched by 2-6 % along a random axis. The field is smooth in
 * space, not per vertex along the normal, so the inner and outer surfaces of a vault move
 * together and never cross. A bump field can leave half a skull nearly where it was, and
 * the geometry would then call it the same person: a distractor that, aligned onto its
 * source, is closer to it than any two different skulls of data/skulls are (median 2.84 %,
 * p90 7.5 % of the radius) is made again with the field 1.5 times larger (its "level"), up
 * to 4 times; a draw still that close is refused and the field drawn again from the next
 * seed of distractor_draw_seed (its "draw"). Deterministic.
 */
#ifndef SWKDD_BENCH_DISTRACTORS_H
#define SWKDD_BENCH_DISTRACTORS_H

#include <stdint.h>

#include "swkdd.h"

/* DISTRACTOR_MAX_VERTICES: a source with more vertices is simplified to it first (the
 * descriptor's own budget is 20,000; coarser distractors make 1,000 of them affordable). */
enum { DISTRACTOR_SEED0 = 700001, DISTRACTOR_MAX_VERTICES = 8000, DISTRACTOR_DRAWS = 8 };

typedef struct {
    swkdd_mesh *mesh;
    swkdd_descriptor *desc;
    int source;    /* index into the sources */
    uint64_t seed; /* its first draw's; the field is drawn from distractor_draw_seed */
    int level;     /* how many times the field was enlarged (see above) */
    int draw;      /* how many draws were refused; DISTRACTOR_DRAWS: all, the last kept */
    int cached;    /* the descriptor came from the cache */
} distractor;

/* The deformed copy of `source` for `seed` at `level` (the field 1.5^level times its
 * drawn size), or NULL when out of memory. */
swkdd_mesh *distractor_mesh(const swkdd_mesh *source, uint64_t seed, int level);

/* The seed the field of a distractor is drawn from after `draw` refusals (draw 0: seed). */
uint64_t distractor_draw_seed(uint64_t seed, int draw);

/* The cache file of one distractor's descriptor under dir: the key is the source mesh's
 * content hash, the seed, the deformation's version, the descriptor format and every
 * descriptor parameter. out gets the path (size bytes); -1 when it does not fit. */
int distractor_cache_path(const char *dir, const swkdd_mesh *source, uint64_t seed,
                          const swkdd_params *params, char *out, size_t size);

/* The descriptor stored at path, its level and its draw, or NULL when there is none (or it
 * is unreadable: it is then described again and rewritten). */
swkdd_descriptor *distractor_cache_read(const char *path, const swkdd_params *params, int *level,
                                        int *draw);

/* Writes d, its level and its draw at path (through a temporary file and a rename); 0 or -1. */
int distractor_cache_write(const char *path, const swkdd_descriptor *d, int level, int draw);

/* Makes n distractors into out (room for n): distractor j deforms sources[j % nsources]
 * with seed DISTRACTOR_SEED0 + j; each descriptor is read from cache_dir (created when
 * missing) or described with params on `threads` threads (1 or 2) and written there.
 * Returns 0, or -1 with a message on stderr (a distractor that cannot be described). */
int distractors_prepare(const swkdd_mesh *const *sources, int nsources, int n,
                        const swkdd_params *params, const char *cache_dir, int threads,
                        distractor *out);
void distractors_free(distractor *d, int n);

/* The simplified source a distractor deforms (a copy; NULL when out of memory). */
swkdd_mesh *distractor_base(const swkdd_mesh *source);

#endif
