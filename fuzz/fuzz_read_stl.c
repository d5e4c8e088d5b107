/*
 * fuzz_read_stl.c — libFuzzer target: swkdd_mesh_read on arbitrary bytes with the STL hint,
 * then round trips of whatever mesh comes out (see fuzz_common.h).
 */
#define FUZZ_HINT SWKDD_FORMAT_STL
#include "fuzz_common.h"
