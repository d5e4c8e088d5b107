/*
 * fuzz_read_off.c — libFuzzer target: swkdd_mesh_read on arbitrary bytes with the OFF hint,
 * then round trips of whatever mesh comes out (see fuzz_common.h).
 */
#define FUZZ_HINT SWKDD_FORMAT_OFF
#include "fuzz_common.h"
