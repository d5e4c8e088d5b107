/*
 * version.c — swkdd_version(): the release of the library a program runs with.
 *
 * The string is made from the SWKDD_VERSION_* macros of swkdd.h when the library is
 * compiled, so a program linked against the shared library learns the release it loaded,
 * which may be newer than the header it was compiled with.
 */
#include "swkdd.h"

#define SWKDD_STRINGIFY_(x) #x
#define SWKDD_STRINGIFY(x) SWKDD_STRINGIFY_(x)

const char *swkdd_version(void)
{
    return SWKDD_STRINGIFY(SWKDD_VERSION_MAJOR) "." SWKDD_STRINGIFY(SWKDD_VERSION_MINOR) "."
        SWKDD_STRINGIFY(SWKDD_VERSION_PATCH);
}
