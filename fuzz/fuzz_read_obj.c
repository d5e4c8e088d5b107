/*
 * fuzz_read_obj.c — libFuzzer target: swkdd_mesh_read on arbitrary bytes with the OBJ hint,
 * then round trips of whatever mesh comes out (see fuzz_common.h).
 */
#define FUZZ_HINT SWKDD_FORMAT_OBJ
#include "fuzz_common.h"
