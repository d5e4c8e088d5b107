/*
 * swkdd.h — the one public header of libswkdd.
 *
 * libswkdd turns a triangle mesh of a skull into its SWKDD descriptor (synthetic wave
 * kernel distance distribution, see docs/method.md and SPEC) and compares descriptors.
 * It owns: mesh reading (OBJ, PLY, STL, OFF from memory), cleaning, simplification, the
 * Laplace–Beltrami operator, the eigensolver, the descriptor, the similarity and the
 * alignment of two meshes (verification by superimposition).
 *
 * Rules of the API, in the style of jansson:
 *   - every name starts with swkdd_ / SWKDD_; objects are opaque and freed by their
 *     own *_free function (NULL is accepted and ignored);
 *   - functions that can fail take a swkdd_error * (may be NULL) and return NULL or a
 *     negative number on failure, filling the error with a code, a text that names the
 *     problem and, for parse errors, the line and byte offset;
 *   - no I/O: the library reads only the bytes it is handed, keeps no global state and
 *     may be called from several threads at once on different objects;
 *   - a descriptor is the same to the last bit on every machine when the BLAS and the
 *     OpenMP underneath run one thread each (OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1, as
 *     the swkdd program runs them); with their threads its last bits follow their thread
 *     count (relative differences of about 1e-12).
 *
 * Ownership and lifetimes:
 *   - a function that returns a new object (swkdd_mesh_read, swkdd_describe, swkdd_align,
 *     ...) gives it to the caller, who frees it with its *_free; nothing else frees it;
 *   - arguments are borrowed for the call only: the library copies what it keeps (a mesh
 *     given to swkdd_align_target_new, the arrays given to swkdd_mesh_new or
 *     swkdd_descriptor_from_parts) and keeps no pointer to the caller's memory after it
 *     returns;
 *   - a pointer returned by an accessor of an object (swkdd_mesh_vertices,
 *     swkdd_descriptor_vector, swkdd_descriptor_params, swkdd_alignment_figures, ...)
 *     points into that object: it is read-only and valid until the object is freed (or, for
 *     a mesh, until it is changed in place: swkdd_mesh_clean, swkdd_mesh_simplify*,
 *     swkdd_mesh_transform);
 *   - names (swkdd_error_code_name, swkdd_format_name, swkdd_version, ...) are static
 *     strings, valid for the life of the program;
 *   - memory the library hands over as bytes (swkdd_mesh_write's *out) is malloc'ed and the
 *     caller frees it with free().
 */
#ifndef SWKDD_H
#define SWKDD_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The library's release, MAJOR.MINOR.PATCH (semantic versioning: MAJOR changes when a
 * program built against an older release may no longer build, link or work the same; it
 * is the shared library's soname, libswkdd.so.MAJOR). The Makefile reads these three lines. */
#define SWKDD_VERSION_MAJOR 1
#define SWKDD_VERSION_MINOR 0
#define SWKDD_VERSION_PATCH 0
/* "MAJOR.MINOR.PATCH" of the library the program runs with (which may be newer than the
 * header it was built with); a static string. */
const char *swkdd_version(void);

/* The descriptor format, bumped whenever a change alters descriptor values: descriptors
 * of different formats are never compared. What each format changed and how an older
 * descriptor or database is read: docs/descriptor-formats.md. */
#define SWKDD_FORMAT_VERSION 7

/* ---------------------------------------------------------------------------------
 * Errors
 * ------------------------------------------------------------------------------- */
typedef enum {
    SWKDD_OK = 0,
    SWKDD_ERR_USAGE,    /* invalid argument or parameter from the caller */
    SWKDD_ERR_FORMAT,   /* the bytes are not a mesh format we know */
    SWKDD_ERR_PARSE,    /* a known format, but malformed (line/offset say where) */
    SWKDD_ERR_MESH,     /* parsed, but unusable: too few vertices, NaN coordinates, ... */
    SWKDD_ERR_LIMIT,    /* exceeds a configured limit (vertex count, size) */
    SWKDD_ERR_NOMEM,    /* allocation failed */
    SWKDD_ERR_NUMERIC,  /* factorisation or eigensolver failed */
    SWKDD_ERR_MISMATCH  /* descriptors with different parameters or versions */
} swkdd_error_code;

#define SWKDD_ERROR_TEXT_LENGTH 240

typedef struct {
    swkdd_error_code code;
    long line;        /* 1-based text line of a parse error, 0 when not applicable */
    long long offset; /* byte offset into the input, -1 when not applicable */
    char text[SWKDD_ERROR_TEXT_LENGTH];
} swkdd_error;

/* A stable lower-case name for an error code ("parse", "limit", ...); a static string. */
const char *swkdd_error_code_name(swkdd_error_code code);

/* ---------------------------------------------------------------------------------
 * Meshes
 * ------------------------------------------------------------------------------- */
typedef enum {
    SWKDD_FORMAT_UNKNOWN = 0,
    SWKDD_FORMAT_OBJ,
    SWKDD_FORMAT_PLY,
    SWKDD_FORMAT_STL,
    SWKDD_FORMAT_OFF
} swkdd_format;

/* Byte encodings for writing; readers accept all of them. */
typedef enum {
    SWKDD_ENCODING_ASCII = 0,
    SWKDD_ENCODING_BINARY_LE, /* PLY binary_little_endian, binary STL */
    SWKDD_ENCODING_BINARY_BE  /* PLY binary_big_endian */
} swkdd_encoding;

/* Guards on what a reader will accept. A header count that the body cannot back is an
 * error whatever these say: no allocation is driven by an unchecked count. */
typedef struct {
    size_t max_vertices; /* vertex records in the file; default 20,000,000 */
    size_t max_faces;    /* triangles after fan triangulation; default 40,000,000 */
} swkdd_read_limits;

void swkdd_read_limits_init(swkdd_read_limits *limits);

typedef struct swkdd_mesh swkdd_mesh;

/* Detects the format from the content (magic words, binary STL size rule). */
swkdd_format swkdd_detect_format(const void *data, size_t size);
const char *swkdd_format_name(swkdd_format format);        /* "obj", "ply", ... */
swkdd_format swkdd_format_from_name(const char *name);     /* "ply", ".PLY", "x.ply" */

/* Parses a mesh from memory. The format is detected from the content; `hint` is used
 * only when the content is ambiguous (SWKDD_FORMAT_UNKNOWN for none). Polygons are
 * fan-triangulated and vertices with bit-identical coordinates are welded. `limits` may
 * be NULL for the defaults. */
swkdd_mesh *swkdd_mesh_read(const void *data, size_t size, swkdd_format hint,
                            const swkdd_read_limits *limits, swkdd_error *error);

/* Builds a mesh from arrays (copied): xyz has 3*nv doubles, tri 3*nf vertex indices. */
swkdd_mesh *swkdd_mesh_new(const double *xyz, size_t nv, const uint32_t *tri, size_t nf,
                           swkdd_error *error);
swkdd_mesh *swkdd_mesh_copy(const swkdd_mesh *mesh);
void swkdd_mesh_free(swkdd_mesh *mesh);

size_t swkdd_mesh_vertex_count(const swkdd_mesh *mesh);
size_t swkdd_mesh_face_count(const swkdd_mesh *mesh);
/* The mesh's own arrays (3 doubles per vertex, 3 indices per triangle): valid until the
 * mesh is freed or changed in place (cleaned, simplified, transformed). */
const double *swkdd_mesh_vertices(const swkdd_mesh *mesh);
const uint32_t *swkdd_mesh_faces(const swkdd_mesh *mesh);
swkdd_format swkdd_mesh_source_format(const swkdd_mesh *mesh);
/* Vertex records in the source file before welding (0 for swkdd_mesh_new). */
size_t swkdd_mesh_vertices_read(const swkdd_mesh *mesh);

/* x' = A x + t with A the row-major 3x3 in affine[0..8] and t in affine[9..11]. */
void swkdd_mesh_transform(swkdd_mesh *mesh, const double affine[12]);

/* Serialises a mesh; *out is malloc'ed and owned by the caller (free()); on failure *out
 * and *out_size are left as they were. STL and OBJ ignore
 * the byte order of BINARY_BE (STL is little-endian only; OBJ and OFF are text). */
int swkdd_mesh_write(const swkdd_mesh *mesh, swkdd_format format, swkdd_encoding encoding,
                     char **out, size_t *out_size, swkdd_error *error);

/* ---------------------------------------------------------------------------------
 * Cleaning and simplification (SPEC §2)
 * ------------------------------------------------------------------------------- */
typedef enum {
    SWKDD_COMPONENTS_LARGEST = 0, /* keep the component with the largest area */
    SWKDD_COMPONENTS_ALL = 1,
    /* The default: the pieces in contact with the largest one (within two median edge
     * lengths, directly or through others) are described together, bridged into one
     * surface; loose pieces are dropped (core/glue.c). swkdd_mesh_clean keeps every
     * piece in this mode; the pipeline glues after the vertex budget. */
    SWKDD_COMPONENTS_GLUED = 2
} swkdd_components;
const char *swkdd_components_name(swkdd_components mode); /* "largest", "all", "glued" */
int swkdd_components_from_name(const char *name, swkdd_components *out);

typedef struct {
    size_t vertices_read;        /* vertex records in the file */
    size_t vertices_in;          /* distinct vertices after welding */
    size_t faces_in;             /* triangles as read */
    size_t faces_degenerate;     /* dropped: repeated vertex or (near-)zero area */
    size_t faces_duplicate;      /* dropped: same vertex set as an earlier face */
    size_t vertices_unreferenced;/* dropped: used by no face */
    size_t components;           /* connected components after cleaning */
    size_t components_kept;
    size_t boundary_loops;       /* of the kept surface */
    double boundary_length;      /* of those loops, input units (0: closed, or not known) */
    size_t nonmanifold_edges;    /* edges with more than two faces (kept surface) */
    size_t nonmanifold_vertices; /* vertices whose faces do not form one fan */
    double kept_area_fraction;   /* kept area / cleaned area, in [0, 1] */
    double area;                 /* kept surface area in input units squared */
    double bbox_min[3], bbox_max[3]; /* of the kept surface, input units */
    size_t vertices;             /* vertices the spectral step used */
    size_t faces;                /* faces the spectral step used */
    int simplified;              /* 1 if the vertex budget forced simplification */
    size_t vertices_before_simplify;
} swkdd_mesh_stats;

/* Cleans in place as SPEC §2 says and fills the stats fields it owns (all but
 * vertices_read when the mesh did not come from a reader, and the simplify fields).
 * Fails with SWKDD_ERR_MESH if a referenced vertex is not finite or nothing is left. */
int swkdd_mesh_clean(swkdd_mesh *mesh, swkdd_components mode, swkdd_mesh_stats *stats,
                     swkdd_error *error);

/* Quadric edge-collapse simplification (Garland–Heckbert) in place, to at most
 * target_faces triangles. Keeps boundaries and does not flip triangles. Stops early
 * (more faces than asked) when no collapse is left that keeps the surface valid;
 * non-manifold edges and vertices are left as they are. Expects a cleaned mesh. */
int swkdd_mesh_simplify(swkdd_mesh *mesh, size_t target_faces, swkdd_error *error);
/* The same with a vertex budget: collapses until at most max_vertices vertices remain
 * (on a closed surface F ~ 2V, so this is about target_faces = 2 * max_vertices). */
int swkdd_mesh_simplify_to_vertices(swkdd_mesh *mesh, size_t max_vertices,
                                    swkdd_error *error);

/* ---------------------------------------------------------------------------------
 * Descriptor parameters
 * ------------------------------------------------------------------------------- */
typedef enum {
    SWKDD_LAPLACIAN_COTAN = 0,     /* cotangent weights on the mesh as given */
    SWKDD_LAPLACIAN_INTRINSIC = 1  /* intrinsic Delaunay on the tufted cover */
} swkdd_laplacian;

/* Where wkdd_cdf's thresholds start (SPEC §7 and docs/method.md "The CDF's range").
 * ZERO starts at distance 0, the continuum limit of the closest pair; MIN is SPEC §7
 * literally, the closest pair of samples, which moves with the sample spacing and so
 * with the mesh's resolution. ZERO is the default: it won on `make bench-accuracy`. */
typedef enum {
    SWKDD_CDF_RANGE_ZERO = 0,
    SWKDD_CDF_RANGE_MIN = 1
} swkdd_cdf_range;

/* Which mass matrix the spectrum variant reads its eigenvalues with (docs/method.md
 * "The mass of the spectrum"). MIXED, the default: each eigenpair's Rayleigh quotient
 * under the average of the lumped (SPEC §3) and the consistent linear-element mass
 * matrices (Marfurt 1984), whose discretisation errors are of opposite sign, so a coarse
 * and a fine mesh of one skull give nearly the same spectrum. LUMPED: the eigenvalues as
 * solved, as every descriptor made before this parameter existed (and a stored
 * descriptor without it) reads. SWKDD, wkdd_cdf and wkdd_svd do not depend on it. */
typedef enum {
    SWKDD_SPECTRUM_MASS_MIXED = 0,
    SWKDD_SPECTRUM_MASS_LUMPED = 1
} swkdd_spectrum_mass;

/* What the spectral step does with the open borders of the kept surface (core/holes.c,
 * docs/method.md "Capped holes"). CAPPED, the default: each simple border loop that is
 * not a glued seam is first closed by a cone of the mesh's own resolution, so that a cut's
 * or a fragment's border does not become part of its shape. OPEN: nothing, the
 * Laplacian's natural boundary condition, as every descriptor made before this parameter
 * existed (and a stored descriptor without it) reads. Every variant depends on it. */
typedef enum {
    SWKDD_HOLES_OPEN = 0,
    SWKDD_HOLES_CAPPED = 1
} swkdd_holes;

/* What the spectral step does to the positions of the prepared, area-1 surface first
 * (core/fairing.c, docs/method.md "Fairing"). IMPLICIT, the default: one backward-Euler
 * step of the mean-curvature flow, (M + t L) x' = M x, with t = 1 / (32 pi k), so that
 * geometry at the scale of the k-th mode is kept to within 11 % and vertex noise, far
 * finer, is removed. NONE: the positions as cleaned (SPEC §2), as every descriptor made
 * before this parameter existed (and a stored descriptor without it) reads. Every variant
 * depends on it. */
typedef enum {
    SWKDD_FAIRING_NONE = 0,
    SWKDD_FAIRING_IMPLICIT = 1
} swkdd_fairing;

typedef struct {
    int k;                 /* eigenpairs, default 100 */
    int energies;          /* WKS energies E, default 100 */
    double wks_variance;   /* v in sigma = v (e_max - e_min) / E, default 6 */
    int samples;           /* sample points m, default 1000 */
    int bins;              /* descriptor length I, default 64 */
    swkdd_laplacian laplacian;
    swkdd_cdf_range cdf_range;
    swkdd_components components;
    size_t max_vertices;   /* vertex budget before simplification; 0 = no budget */
    swkdd_spectrum_mass spectrum_mass;
    swkdd_holes holes;
    swkdd_fairing fairing;
} swkdd_params;

void swkdd_params_init(swkdd_params *params);
int swkdd_params_check(const swkdd_params *params, swkdd_error *error);
const char *swkdd_laplacian_name(swkdd_laplacian laplacian); /* "cotan", "intrinsic" */
int swkdd_laplacian_from_name(const char *name, swkdd_laplacian *out);
const char *swkdd_cdf_range_name(swkdd_cdf_range range); /* "zero", "min" */
int swkdd_cdf_range_from_name(const char *name, swkdd_cdf_range *out);
const char *swkdd_spectrum_mass_name(swkdd_spectrum_mass mass); /* "mixed", "lumped" */
int swkdd_spectrum_mass_from_name(const char *name, swkdd_spectrum_mass *out);
const char *swkdd_holes_name(swkdd_holes holes); /* "open", "capped" ("unknown") */
int swkdd_holes_from_name(const char *name, swkdd_holes *out);
const char *swkdd_fairing_name(swkdd_fairing fairing); /* "none", "implicit" ("unknown") */
int swkdd_fairing_from_name(const char *name, swkdd_fairing *out);

/* ---------------------------------------------------------------------------------
 * Descriptors
 * ------------------------------------------------------------------------------- */
/* The rankings a descriptor offers. SWKDD, wkdd_cdf and wkdd_svd are SPEC §7. SPECTRUM
 * is the normalised Laplace-Beltrami spectrum (ShapeDNA-style: the log of the non-zero
 * eigenvalues of the area-1 surface, the first `bins` of them one per entry (fewer:
 * interpolated to `bins` points), z-scored, times
 * SWKDD_SPECTRUM_SCALE); it ranks by shape far more reliably than the distance
 * distribution on damaged, cut and resampled skulls (docs/method.md "The default
 * ranking", `make bench-accuracy`), so it is the default. */
typedef enum {
    SWKDD_VARIANT_SWKDD = 0,
    SWKDD_VARIANT_CDF = 1,      /* wkdd_cdf */
    SWKDD_VARIANT_SVD = 2,      /* wkdd_svd */
    SWKDD_VARIANT_SPECTRUM = 3  /* the normalised spectrum: the default ranking */
} swkdd_variant;
#define SWKDD_VARIANT_COUNT 4
#define SWKDD_VARIANT_DEFAULT SWKDD_VARIANT_SPECTRUM
/* The z-scored log spectrum is multiplied by this so that exp(-d) spreads like SWKDD's
 * (docs/descriptor-formats.md "The spectrum's scale"). A fixed constant of the format. */
#define SWKDD_SPECTRUM_SCALE 20.0
/* "swkdd", "wkdd_cdf", "wkdd_svd", "spectrum" */
const char *swkdd_variant_name(swkdd_variant v);
int swkdd_variant_from_name(const char *name, swkdd_variant *out);
/* 1 if the variant's stored vector is already the one distances are taken on (SWKDD and
 * spectrum), 0 if it is z-scored first (wkdd_cdf, wkdd_svd). */
int swkdd_variant_is_comparable(swkdd_variant v);

/* The spectrum variant's vector from k eigenvalues (ascending, zero modes included),
 * written to out (bins; the first bins non-zero modes, one per entry): the lumped-mass
 * spectrum from a descriptor's eigenvalues (how a database of format 1 gains it on
 * upgrade), or the mixed-mass one from the Rayleigh quotients the pipeline computes.
 * Fails on fewer than 2 non-zero eigenvalues or on non-positive or descending ones. */
int swkdd_spectrum_vector(const double *evals, int k, int bins, double *out,
                          swkdd_error *error);

/* Wall time of each stage in milliseconds. */
typedef struct {
    double parse_ms, clean_ms, simplify_ms, laplacian_ms, eigs_ms, descriptor_ms, total_ms;
} swkdd_timings;

typedef struct swkdd_descriptor swkdd_descriptor;

/* The whole pipeline on a mesh (not modified): clean, simplify to the vertex budget,
 * normalise area, Laplacian, eigenpairs, descriptor. */
swkdd_descriptor *swkdd_describe(const swkdd_mesh *mesh, const swkdd_params *params,
                                 swkdd_error *error);
/* The same from file bytes; parse time is included in the timings. */
swkdd_descriptor *swkdd_describe_bytes(const void *data, size_t size, swkdd_format hint,
                                       const swkdd_read_limits *limits,
                                       const swkdd_params *params, swkdd_error *error);

/* Rebuilds a descriptor from stored parts (e.g. JSON or a database row); the arrays and
 * params are copied, so the caller may free them as soon as this returns. `version` must equal SWKDD_FORMAT_VERSION. stats may be NULL. The spectrum:
 * with params->spectrum_mass LUMPED it is a function of the eigenvalues and is recomputed
 * from them (a spectrum given beside them must agree with it to 1e-9 (1 + |value|), slack
 * for a 17-digit text round trip only); with MIXED it
 * depends on the eigenvectors, which are not stored, so it is a part and must be given
 * (finite, z-scored and scaled as swkdd_spectrum_vector leaves it). */
swkdd_descriptor *swkdd_descriptor_from_parts(const swkdd_params *params, int version,
                                              const double *eigenvalues, int k,
                                              const double *swkdd, const double *wkdd_cdf,
                                              const double *wkdd_svd, const double *spectrum,
                                              int bins, const swkdd_mesh_stats *stats,
                                              swkdd_error *error);
void swkdd_descriptor_free(swkdd_descriptor *d);

/* The accessors below return pointers into the descriptor: read-only, valid until
 * swkdd_descriptor_free(d). */
const swkdd_params *swkdd_descriptor_params(const swkdd_descriptor *d);
int swkdd_descriptor_version(const swkdd_descriptor *d);
const swkdd_mesh_stats *swkdd_descriptor_stats(const swkdd_descriptor *d);
const swkdd_timings *swkdd_descriptor_timings(const swkdd_descriptor *d);
/* The format of the bytes swkdd_describe_bytes read (detected from the content, else the
 * hint); SWKDD_FORMAT_UNKNOWN for a descriptor made from a mesh or from parts. */
swkdd_format swkdd_descriptor_source_format(const swkdd_descriptor *d);
/* The raw vector of a variant (length = bins): SWKDD, wkdd_cdf, wkdd_svd or spectrum. */
const double *swkdd_descriptor_vector(const swkdd_descriptor *d, swkdd_variant v);
int swkdd_descriptor_bins(const swkdd_descriptor *d);
const double *swkdd_descriptor_eigenvalues(const swkdd_descriptor *d, int *count);
/* The k values the spectrum vector was read from (zero modes included, ascending): with
 * spectrum_mass = lumped the eigenvalues; with mixed their mixed-mass Rayleigh quotients,
 * which only a descriptor computed from a mesh holds (NULL and *count = 0 for one rebuilt
 * from parts: they are not stored). For studying readings of the spectrum offline
 * (bench_accuracy --dump-vectors, bench/spectrum_readings.py). */
const double *swkdd_descriptor_spectrum_modes(const swkdd_descriptor *d, int *count);

/* The vector that distances are taken on: the variant's vector z-scored (SPEC §8),
 * written to the caller's `out`, which has room for bins doubles. */
void swkdd_descriptor_comparable(const swkdd_descriptor *d, swkdd_variant v, double *out);

/* ---------------------------------------------------------------------------------
 * Warnings: a descriptor that was computed but deserves less trust than usual
 * (docs/method.md "Warnings"). Derived from the stats and parameters, never stored.
 * ------------------------------------------------------------------------------- */
typedef enum {
    /* The spectral step used fewer vertices than the m sample points, so every vertex is
     * a sample and the descriptor drifts with the mesh's resolution (make bench-accuracy,
     * "resolution sweep"). Not raised when the stats do not say (vertices = 0). */
    SWKDD_WARNING_COARSE_MESH = 1u << 0,
    /* The kept surface's open border is longer than SWKDD_OPEN_BORDER_RATIO sqrt(area):
     * longer than the rim of a round hole a quarter of the surface in size, so this is a
     * fragment, has a large part cut away, or is broken into pieces with open fracture
     * surfaces, and a global descriptor ranks a fragment far less reliably (make
     * bench-accuracy: a quarter missing, 56 % found first); verify by alignment, widely.
     * Not raised when the stats do not say (boundary_length or area 0). */
    SWKDD_WARNING_OPEN_BORDER = 1u << 1
} swkdd_warning;
#define SWKDD_WARNING_COUNT 2
/* 2 sqrt(pi / 4) = sqrt(pi): the rim of a round hole of area A/4, over sqrt(A). */
#define SWKDD_OPEN_BORDER_RATIO 1.7724538509055159

/* The warnings (a bit set of swkdd_warning) for what the spectral step used. */
unsigned swkdd_warnings(const swkdd_mesh_stats *stats, const swkdd_params *params);
unsigned swkdd_descriptor_warnings(const swkdd_descriptor *d);
/* The stable code of one warning ("coarse_mesh"), a static string; NULL for a value that
 * is not one. */
const char *swkdd_warning_name(swkdd_warning w);
/* One sentence with the figures, e.g. "931 vertices used, fewer than the 1000 sample
 * points: ...", written to buf (always terminated); returns buf. A buffer of
 * SWKDD_WARNING_TEXT_LENGTH holds every message whole. */
#define SWKDD_WARNING_TEXT_LENGTH 512
const char *swkdd_warning_message(swkdd_warning w, const swkdd_mesh_stats *stats,
                                  const swkdd_params *params, char *buf, size_t size);

/* ---------------------------------------------------------------------------------
 * Similarity (SPEC §8)
 * ------------------------------------------------------------------------------- */
/* 0 if a and b were computed with the same parameters and version; otherwise
 * SWKDD_ERR_MISMATCH naming the first difference. */
int swkdd_check_comparable(const swkdd_descriptor *a, const swkdd_descriptor *b,
                           swkdd_error *error);
/* The parameters' part of that rule: the fields that change what a descriptor means (the
 * vertex budget and component mode only change the preprocessing). */
int swkdd_params_comparable(const swkdd_params *a, const swkdd_params *b, swkdd_error *error);
/* Distance d = mean |a_j - b_j| over comparable vectors and similarity exp(-d). */
int swkdd_compare(const swkdd_descriptor *a, const swkdd_descriptor *b, swkdd_variant v,
                  double *distance, double *similarity, swkdd_error *error);
/* The same on raw comparable vectors of length n: mean absolute difference. */
double swkdd_vector_distance(const double *a, const double *b, int n);
/* In-place z-score with the population standard deviation (constant vector -> zeros). */
void swkdd_zscore(double *v, int n);


/* ---------------------------------------------------------------------------------
 * Alignment: verification by superimposition (core/align.c, docs/method.md
 * "Verification by alignment"). A moving mesh is brought onto a fixed one by a rotation
 * (det +1: a mirror image is never aligned as identical), a uniform scale and a
 * translation, from many starts, by trimmed ICP that copes with partial overlap (a
 * fragment against a whole skull); then every moving vertex gets its distance to the
 * fixed surface. Lengths are in the fixed mesh's units; *_rel figures are divided by the
 * fixed mesh's RMS radius (area-weighted RMS distance of its surface from its centroid).
 * ------------------------------------------------------------------------------- */
typedef struct {
    double tolerance;     /* overlap: a moving vertex within tolerance * RMS radius of the
                           * fixed surface counts as overlapping; default 0.02 */
    double min_overlap;   /* smallest share of points trimmed ICP may keep, default 0.3 */
    double trim_lambda;   /* the trim minimises RMS / share^lambda, default 2 */
    int allow_scale;      /* 1 (default): rotation, uniform scale and translation; 0: rigid */
    size_t coarse_points; /* moving points the best starts are refined on, default 600 */
    size_t fine_points;   /* moving points of the final refinement, default 1000 */
    int max_iterations;   /* ICP iterations of each refinement, default 25 */
    int partial;          /* 1: the moving mesh is a part (a fragment, half a skull): the
                           * spread rotations start from the 6 offset places too and more
                           * of the best starts are refined (about 2.5-3 times the
                           * cost); default 0 */
} swkdd_align_params;

void swkdd_align_params_init(swkdd_align_params *params);
int swkdd_align_params_check(const swkdd_align_params *params, swkdd_error *error);

/* A fixed mesh made ready for many alignments (its nearest-neighbour tree, its frame);
 * read-only once built, so several threads may align onto one target at once. The mesh
 * is copied: the caller may free `fixed` as soon as this returns. Free the target only
 * after every swkdd_align onto it has returned; the alignments it gave stay valid. Fails with SWKDD_ERR_MESH for fewer than 4 vertices, no triangle, a
 * non-finite coordinate or all vertices at one point. */
typedef struct swkdd_align_target swkdd_align_target;
swkdd_align_target *swkdd_align_target_new(const swkdd_mesh *fixed, swkdd_error *error);
void swkdd_align_target_free(swkdd_align_target *target);
double swkdd_align_target_radius(const swkdd_align_target *target);

typedef struct {
    /* x_fixed = transform[0..8] (row-major, = scale * rotation) x + transform[9..11], the
     * layout of swkdd_mesh_transform. */
    double transform[12];
    double rotation[9];     /* row-major, det +1 */
    double scale;
    double translation[3];
    double fixed_radius;    /* the fixed mesh's RMS radius, fixed units */
    double tolerance;       /* the overlap tolerance, fixed units */
    double rms, rms_trimmed, median, p90;                 /* fixed units */
    double rms_rel, rms_trimmed_rel, median_rel, p90_rel; /* / fixed_radius */
    double overlap;         /* share of moving vertices within tolerance, [0, 1] */
    double trim_fraction;   /* share of moving vertices the trimmed RMS is taken over */
    size_t vertices;        /* moving vertices = length of the deviations */
    int start;              /* which start won (core/align.c: below 175, offset * 25 +
                             * rotation; from 175, 175 + offset * 200 + one of the spread
                             * rotations, offset 0 unless partial) */
    int iterations;         /* ICP iterations run in all */
} swkdd_align_figures;

typedef struct swkdd_alignment swkdd_alignment;

/* The argument order of both: the mesh that moves first, what it is brought onto second,
 * as the command line's `swkdd align A B` puts A onto B. The two arguments of
 * swkdd_align are of different types, so a call written for the other order does not
 * compile; swkdd_align_meshes, whose two are both meshes, follows the same order.
 *
 * Aligns `moving` onto the target. Fails with SWKDD_ERR_MESH on an unusable moving mesh
 * (as for the target, but triangles are not needed), SWKDD_ERR_USAGE on bad params or a
 * NULL target. `params` may be NULL for the defaults. The result owns its figures and
 * deviations; it keeps no pointer to `moving` or to the target. */
swkdd_alignment *swkdd_align(const swkdd_mesh *moving, const swkdd_align_target *fixed,
                             const swkdd_align_params *params, swkdd_error *error);
/* The same for one pair: builds the target from `fixed` and frees it. */
swkdd_alignment *swkdd_align_meshes(const swkdd_mesh *moving, const swkdd_mesh *fixed,
                                    const swkdd_align_params *params, swkdd_error *error);
void swkdd_alignment_free(swkdd_alignment *alignment);
/* Both point into the alignment: read-only, valid until swkdd_alignment_free. */
const swkdd_align_figures *swkdd_alignment_figures(const swkdd_alignment *alignment);
/* Distance of every moving vertex (in the moving mesh's order, after the transform) to
 * the fixed surface, fixed units; *count = the moving mesh's vertex count (count may be
 * NULL). */
const double *swkdd_alignment_deviations(const swkdd_alignment *alignment, size_t *count);

#ifdef __cplusplus
}
#endif
#endif
