/*
 * enrol_import.h — taking descriptors computed elsewhere (`swkdd describe --out` on a
 * cluster) with their meshes: the checks before enrol_mesh stores them, and the random
 * sample described again here.
 *
 * A pair is taken when the descriptor's "mesh_sha256" names the mesh's bytes, it reads
 * back (descriptor_json.h: format, lengths, finite and plausible vectors) and its
 * parameters are the database's (registry_check_descriptor names the one that differs).
 * That proves the form, not the numbers: a forged or wrong descriptor of the right form
 * passes. So a seeded random sample of every batch is described again from its mesh and
 * must agree within ENROL_IMPORT_TOLERANCE; the seed is chosen at random per batch unless
 * given (an uploader who knew it would know which entries go unchecked) and written to
 * the log and the audit, so the choice can be repeated.
 */
#ifndef SWKDD_ENROL_IMPORT_H
#define SWKDD_ENROL_IMPORT_H

#include <jansson.h>
#include <stdint.h>

#include "registry.h"
#include "swkdd.h"

/* |given - recomputed| <= tolerance * max(1, |given|, |recomputed|) for every entry of
 * every vector and eigenvalue. On one machine a descriptor is reproduced bit for bit;
 * another CPU or BLAS build rounds differently (other summation orders in the sparse
 * factorisation and the eigensolver), which moves entries by about 1e-12 to 1e-9 here.
 * Different skulls' descriptors differ by 1e-2 and more per entry, so 1e-6 passes rounding
 * with a margin of 1000 and catches any edit that could change a ranking. */
#define ENROL_IMPORT_TOLERANCE 1e-6
#define ENROL_IMPORT_SAMPLE 0.02 /* the default share of a batch described again */

/* The descriptor of a pair from its JSON object: checks the SHA-256 it names against
 * sha, reads it and checks it against the database. NULL with the error (naming what
 * is wrong) otherwise. */
swkdd_descriptor *enrol_import_read(const registry *reg, const json_t *obj, const char *sha,
                                    swkdd_error *e);

/* Whether entries have something to check: for each i with want[i] set, has[i] becomes 1
 * when entry i's mesh has a descriptor in the batch and 0 when it has none (an unreadable
 * mesh has none). 0, or -1 with the error when the batch cannot be read at all. */
typedef int (*enrol_import_probe)(void *ctx, const unsigned char *want, unsigned char *has,
                                  swkdd_error *e);

/* Which of n entries (each known by a key: its file name) are described again: each whose
 * seeded hash falls below rate and that has a descriptor, and at least one when rate > 0
 * and any entry has a descriptor: the one of the smallest hash among those that have one.
 * probe says which have one; it is asked about the drawn entries, then, when none of them
 * has one, about the others in rising order of hash, 1, 2, 4, ... at a time, so a batch
 * whose meshes all have descriptors costs one more probe of one entry. A NULL probe
 * counts every entry as having one. picked[i] is set to 0 or 1; returns how many were
 * picked, or -1 with the probe's error. rate >= 1 picks all that have one. */
int enrol_import_sample(uint64_t seed, double rate, const char *const *keys, int n,
                        enrol_import_probe probe, void *ctx, unsigned char *picked,
                        swkdd_error *e);
/* A seed from the system's random source (or the clock when it has none). */
uint64_t enrol_import_seed(void);

/* Describes the mesh again with the database's parameters and compares: 0 when every
 * entry agrees within tolerance, -1 otherwise with SWKDD_ERR_MISMATCH naming the entry of
 * the largest difference and both values (or the describing step's own error). */
int enrol_import_verify(const registry *reg, const void *bytes, size_t size, swkdd_format hint,
                        const swkdd_read_limits *limits, const swkdd_descriptor *given,
                        double tolerance, swkdd_error *e);

#endif
