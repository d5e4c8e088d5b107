/*
 * alignment_out.h — an alignment (swkdd.h, "Alignment") as the command line and the
 * daemon hand it out: the JSON object and the vertex-coloured PLY of the moving mesh
 * in the fixed mesh's frame. Shared by `swkdd align` and POST /v1/compare, /v1/search.
 *
 *   { "transform": {"matrix": [[4] x 3], "rotation": [[3] x 3], "scale", "translation"},
 *     "fixed_radius", "tolerance",            -- fixed mesh units
 *     "distances": {"rms", "rms_trimmed", "median", "p90"},   -- fixed mesh units
 *     "relative":  {"rms", "rms_trimmed", "median", "p90"},   -- / fixed_radius
 *     "overlap", "trim_fraction", "vertices", "start", "iterations",
 *     "colour_scale": {"min", "max", "max_relative", "colours": ["#rrggbb" x 5]},
 *     "deviations": {"mesh": "moving", "count", "values": [count]} -- when asked }
 *
 * The colour scale is fixed relative to the fixed mesh (0 to 5 % of its RMS radius,
 * blue - cyan - green - yellow - red, red above), so two maps compare at a glance.
 */
#ifndef SWKDD_ALIGNMENT_OUT_H
#define SWKDD_ALIGNMENT_OUT_H

#include <jansson.h>
#include <stddef.h>

#include "swkdd.h"

#define ALIGNMENT_COLOUR_MAX_RELATIVE 0.05

/* New reference, or NULL when out of memory. */
json_t *alignment_to_json(const swkdd_alignment *a, int with_deviations);

/* The moving mesh transformed into the fixed frame, each vertex coloured by its
 * deviation, as binary little-endian PLY (doubles, uchar colours) in a malloc'ed
 * buffer; the colour scale in its header comments. 0, or -1 when out of memory. */
int alignment_ply(const swkdd_mesh *moving, const swkdd_alignment *a, char **out,
                  size_t *size);

#endif
