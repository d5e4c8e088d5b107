/*
 * fuzz_read_ply.c — libFuzzer target: swkdd_mesh_read on arbitrary bytes with the PLY hint,
 * then round trips of whatever mesh comes out (see fuzz_common.h).
 */
#define FUZZ_HINT SWKDD_FORMAT_PLY
#include "fuzz_common.h"
