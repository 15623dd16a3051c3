#include <string.h>

#include "check.h"
#include "text.h"

void test_text(void)
{
    char buf[16];
    size_t len = text_append(buf, 0u, sizeof buf, "n=");
    len = text_append_uint(buf, len, sizeof buf, 0u);
    CHECK(strcmp(buf, "n=0") == 0 && len == 3u);
    len = text_append_int(buf, 0u, sizeof buf, -2147483647 - 1);
    CHECK(strcmp(buf, "-2147483648") == 0 && len == 11u);
    len = text_append_uint(buf, 0u, sizeof buf, 4294967295u);
    CHECK(strcmp(buf, "4294967295") == 0 && len == 10u);
    len = text_append_int(buf, 0u, sizeof buf, 42);
    CHECK(strcmp(buf, "42") == 0 && len == 2u);
    /* Bounded: never more than cap - 1 characters, always terminated. */
    len = text_append(buf, 0u, sizeof buf, "0123456789abcdefghij");
    CHECK(len == 15u && buf[15] == '\0' && buf[14] == 'e');
    len = text_append_uint(buf, len, sizeof buf, 7u);
    CHECK(len == 15u);
    char tiny[4];
    len = text_append_int(tiny, 0u, sizeof tiny, -12345);
    CHECK(len == 3u && strcmp(tiny, "-12") == 0);
}
