/*
 * embed.h — EMBED(symbol, "path"): a file's bytes, NUL-terminated, compiled into the
 * binary with the assembler's .incbin (path relative to the repository root, where every
 * build rule runs the compiler). The Makefile lists the files as prerequisites of the
 * objects that embed them. Defines `extern const char symbol[]` and symbol_end.
 */
#ifndef SWKDD_EMBED_H
#define SWKDD_EMBED_H

#define EMBED(symbol, file)                                                             \
    __asm__(".pushsection .rodata\n"                                                    \
            ".global " #symbol "\n"                                                     \
            ".hidden " #symbol "\n"                                                     \
            ".type " #symbol ", @object\n"                                              \
            ".balign 16\n" #symbol ":\n"                                                \
            ".incbin \"" file "\"\n"                                                    \
            ".global " #symbol "_end\n"                                                 \
            ".hidden " #symbol "_end\n"                                                 \
            #symbol "_end:\n"                                                           \
            ".byte 0\n"                                                                 \
            ".size " #symbol ", . - " #symbol "\n"                                      \
            ".popsection\n");                                                           \
    extern const char symbol[];                                                         \
    extern const char symbol##_end[]

#endif
