/*
 * migrations.c — embeds schema/NNN_name.sql into the binary (embed.h).
 *
 * Why .incbin: it needs no generated source and no extra tool; the path is relative to
 * the directory the compiler runs in, which is the repository root for every build rule.
 * The Makefile lists schema/NNN_name.sql as prerequisites of this object so an edited
 * migration rebuilds it. To add a migration: add its file and one EMBED line plus one table row.
 */
#include "migrations.h"

#include "embed.h"

EMBED(swkdd_schema_001, "schema/001_init.sql");
EMBED(swkdd_schema_002, "schema/002_auth_audit.sql");
EMBED(swkdd_schema_003, "schema/003_audit_detail.sql");
EMBED(swkdd_schema_004, "schema/004_spectrum.sql");
EMBED(swkdd_schema_005, "schema/005_previews.sql");
EMBED(swkdd_schema_006, "schema/006_record_versions.sql");
EMBED(swkdd_schema_007, "schema/007_redescribe.sql");
EMBED(swkdd_schema_008, "schema/008_audit_redescribe.sql");
EMBED(swkdd_schema_009, "schema/009_descriptor_origin.sql");
EMBED(swkdd_schema_010, "schema/010_models.sql");

static const migration MIGRATIONS[] = {
    {1, "001_init.sql", swkdd_schema_001},
    {2, "002_auth_audit.sql", swkdd_schema_002},
    {3, "003_audit_detail.sql", swkdd_schema_003},
    {4, "004_spectrum.sql", swkdd_schema_004},
    {5, "005_previews.sql", swkdd_schema_005},
    {6, "006_record_versions.sql", swkdd_schema_006},
    {7, "007_redescribe.sql", swkdd_schema_007},
    {8, "008_audit_redescribe.sql", swkdd_schema_008},
    {9, "009_descriptor_origin.sql", swkdd_schema_009},
    {10, "010_models.sql", swkdd_schema_010},
};

const migration *migrations_list(int *count)
{
    *count = (int)(sizeof MIGRATIONS / sizeof MIGRATIONS[0]);
    return MIGRATIONS;
}
