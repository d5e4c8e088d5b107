/*
 * migrations.c — embeds schema/NNN_name.sql into the binary with the assembler's .incbin.
 *
 * Why .incbin: it needs no generated source and no extra tool; the path is relative to
 * the directory the compiler runs in, which is the repository root for every build rule.
 * The Makefile lists schema/NNN_name.sql as prerequisites of this object so an edited migration
 * rebuilds it. To add a migration: add its file and one EMBED line plus one table row.
 */
#include "migrations.h"

#define EMBED(symbol, file)                                                             \
    __asm__(".pushsection .rodata\n"                                                    \
            ".global " #symbol "\n"                                                     \
            ".hidden " #symbol "\n"                                                     \
            ".type " #symbol ", @object\n"                                              \
            ".balign 16\n" #symbol ":\n"                                                \
            ".incbin \"" file "\"\n"                                                    \
            ".byte 0\n"                                                                 \
            ".size " #symbol ", . - " #symbol "\n"                                      \
            ".popsection\n");                                                           \
    extern const char symbol[]

EMBED(swkdd_schema_001, "schema/001_init.sql");

static const migration MIGRATIONS[] = {
    {1, "001_init.sql", swkdd_schema_001},
};

const migration *migrations_list(int *count)
{
    *count = (int)(sizeof MIGRATIONS / sizeof MIGRATIONS[0]);
    return MIGRATIONS;
}
