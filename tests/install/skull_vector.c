/*
 * skull_vector.c — a casework tool's first use of the installed libswkdd.
 *
 * tests/install.test.sh compiles this against an installed library with
 * `pkg-config --cflags --libs swkdd` (shared) and `pkg-config --static` (static) and checks
 * its output against the swkdd binary's. It reads one mesh file (the library does no I/O:
 * the program hands it the bytes), describes it with the default parameters and prints
 *   libswkdd VERSION (header MAJOR.MINOR.PATCH)
 *   format N
 *   spectrum BINS
 * and then the spectrum vector, one value per line.
 */
#include <swkdd.h>

#include <stdio.h>
#include <stdlib.h>

static char *read_all(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    char *data = NULL;
    size_t n = 0, cap = 0, got;
    do {
        if (n == cap) {
            char *grown = realloc(data, cap = cap ? 2 * cap : 1 << 16);
            if (!grown) {
                free(data);
                fclose(f);
                return NULL;
            }
            data = grown;
        }
        got = fread(data + n, 1, cap - n, f);
        n += got;
    } while (got > 0);
    int failed = ferror(f);
    fclose(f);
    if (failed) {
        free(data);
        return NULL;
    }
    *size = n;
    return data;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: skull_vector MESH\n");
        return 2;
    }
    size_t size = 0;
    char *data = read_all(argv[1], &size);
    if (!data) {
        perror(argv[1]);
        return 1;
    }
    swkdd_params params;
    swkdd_params_init(&params);
    swkdd_error error;
    swkdd_descriptor *d = swkdd_describe_bytes(data, size, swkdd_format_from_name(argv[1]),
                                               NULL, &params, &error);
    free(data);
    if (!d) {
        fprintf(stderr, "%s: %s error: %s\n", argv[1], swkdd_error_code_name(error.code),
                error.text);
        return 1;
    }
    printf("libswkdd %s (header %d.%d.%d)\n", swkdd_version(), SWKDD_VERSION_MAJOR,
           SWKDD_VERSION_MINOR, SWKDD_VERSION_PATCH);
    printf("format %d\n", swkdd_descriptor_version(d));
    int bins = swkdd_descriptor_bins(d);
    const double *v = swkdd_descriptor_vector(d, SWKDD_VARIANT_SPECTRUM);
    printf("spectrum %d\n", bins);
    for (int i = 0; i < bins; i++)
        printf("%.17g\n", v[i]);
    swkdd_descriptor_free(d);
    return 0;
}
