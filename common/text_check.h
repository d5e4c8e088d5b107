/*
 * text_check.h — whether bytes are text we accept: well-formed UTF-8 without control
 * characters other than tab, CR and LF (NUL included).
 *
 * The rule for every text that reaches a record or a log: metadata, form fields, query
 * parameters, header fields.
 */
#ifndef SWKDD_TEXT_CHECK_H
#define SWKDD_TEXT_CHECK_H

#include <stddef.h>

/* 0, or -1 (not UTF-8) / -2 (a control character) with the byte offset in *at. */
int text_check(const char *s, size_t n, size_t *at);

#endif
