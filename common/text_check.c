/*
 * text_check.c — the one rule for text that reaches a record or a log (see text_check.h).
 */
#include "text_check.h"

int text_check(const char *s, size_t n, size_t *at)
{
    static const unsigned min_of_len[5] = {0, 0, 0x80, 0x800, 0x10000};
    const unsigned char *p = (const unsigned char *)s;
    for (size_t i = 0; i < n;) {
        unsigned c = p[i];
        int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
        *at = i;
        if (!len || i + (size_t)len > n)
            return -1;
        unsigned cp = len == 1 ? c : c & (0x7Fu >> len);
        for (int k = 1; k < len; k++) {
            if ((p[i + k] & 0xC0) != 0x80)
                return -1;
            cp = (cp << 6) | (p[i + k] & 0x3Fu);
        }
        if (len > 1 && (cp < min_of_len[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)))
            return -1;
        if (len == 1 && (c < 0x20 || c == 0x7f) && c != '\t' && c != '\n' && c != '\r')
            return -2;
        i += (size_t)len;
    }
    return 0;
}
