/* Test driver for the wmr codec, driven line by line from pytest (tests/protocol/).
 *
 * Commands on stdin, one per line; every answer ends with a line ".":
 *   D <hex>                 feed the bytes to a fresh decoder; per frame print
 *                             F <version> <seq> <MSG_NAME> <name=value ...>
 *                             R <hex of the frame re-encoded from the decoded fields>
 *                             G <hex of the signature trailer>   (signed frames only)
 *                           then S <frames_ok> <crc> <malformed> <unknown> <version> <dropped>
 *   E <MSG_NAME> <seq> <name=value ...>
 *                           build the message from the fields (missing ones are 0) and print
 *                             W <hex wire frame>   and   V <validate code> <bad field index>
 *   C <hex> / U <hex>       COBS encode / decode: C <hex> | U <hex> | U ERR <code>
 *   K <hex>                 CRC-32C: K <8 hex digits>
 *   P <param id> <f32 bits> param check: P <error code>
 *   T                       tables: H <version> <hash>; M <id> <name> <size> <crc_extra>
 *                           <frozen>; Q <id> <name> <type> <min> <max> <default> (f32 bits)
 * Values: integers in decimal, f32 as 8 hex digits of its bits, char[N] as 2N hex digits.
 * A line the driver cannot parse prints "ERR <reason>". */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wmr_proto.h"
#include "wmr_reflect.h"

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* Parse hex into out (cap); returns length or -1. */
static long parse_hex(const char *s, uint8_t *out, size_t cap)
{
    size_t n = 0;
    while (*s == ' ') s++;
    while (s[0] != '\0' && s[0] != ' ' && s[0] != '\n') {
        int hi = hexval((unsigned char)s[0]);
        int lo = hexval((unsigned char)s[1]);
        if (hi < 0 || lo < 0 || n >= cap) return -1;
        out[n++] = (uint8_t)(hi * 16 + lo);
        s += 2;
    }
    return (long)n;
}

static void print_hex(const uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; ++i) printf("%02x", p[i]);
}

static uint32_t f32_bits(float f)
{
    uint32_t b;
    memcpy(&b, &f, sizeof b);
    return b;
}

static void print_fields(const wmr_msg_reflect_t *r, const uint8_t *base)
{
    uint16_t i;
    for (i = 0; i < r->leaf_count; ++i) {
        const wmr_leaf_t *lf = &r->leaves[i];
        const uint8_t *p = base + lf->offset;
        printf(" %s=", lf->name);
        switch (lf->kind) {
        case WMR_KIND_U8: { uint8_t v; memcpy(&v, p, sizeof v); printf("%u", (unsigned)v); break; }
        case WMR_KIND_I8: { int8_t v; memcpy(&v, p, sizeof v); printf("%d", (int)v); break; }
        case WMR_KIND_U16: { uint16_t v; memcpy(&v, p, sizeof v); printf("%u", (unsigned)v); break; }
        case WMR_KIND_I16: { int16_t v; memcpy(&v, p, sizeof v); printf("%d", (int)v); break; }
        case WMR_KIND_U32: { uint32_t v; memcpy(&v, p, sizeof v); printf("%" PRIu32, v); break; }
        case WMR_KIND_I32: { int32_t v; memcpy(&v, p, sizeof v); printf("%" PRId32, v); break; }
        case WMR_KIND_U64: { uint64_t v; memcpy(&v, p, sizeof v); printf("%" PRIu64, v); break; }
        case WMR_KIND_I64: { int64_t v; memcpy(&v, p, sizeof v); printf("%" PRId64, v); break; }
        case WMR_KIND_F32: { float v; memcpy(&v, p, sizeof v); printf("%08" PRIx32, f32_bits(v)); break; }
        case WMR_KIND_CHAR: print_hex(p, lf->length); break;
        default: printf("?"); break;
        }
    }
}

static int set_field(const wmr_msg_reflect_t *r, uint8_t *base, const char *name, const char *val)
{
    uint16_t i;
    char *end = NULL;
    for (i = 0; i < r->leaf_count; ++i) {
        const wmr_leaf_t *lf = &r->leaves[i];
        uint8_t *p = base + lf->offset;
        if (strcmp(lf->name, name) != 0) continue;
        switch (lf->kind) {
        case WMR_KIND_U8: { uint8_t v = (uint8_t)strtoul(val, &end, 10); memcpy(p, &v, sizeof v); break; }
        case WMR_KIND_I8: { int8_t v = (int8_t)strtol(val, &end, 10); memcpy(p, &v, sizeof v); break; }
        case WMR_KIND_U16: { uint16_t v = (uint16_t)strtoul(val, &end, 10); memcpy(p, &v, sizeof v); break; }
        case WMR_KIND_I16: { int16_t v = (int16_t)strtol(val, &end, 10); memcpy(p, &v, sizeof v); break; }
        case WMR_KIND_U32: { uint32_t v = (uint32_t)strtoul(val, &end, 10); memcpy(p, &v, sizeof v); break; }
        case WMR_KIND_I32: { int32_t v = (int32_t)strtol(val, &end, 10); memcpy(p, &v, sizeof v); break; }
        case WMR_KIND_U64: { uint64_t v = (uint64_t)strtoull(val, &end, 10); memcpy(p, &v, sizeof v); break; }
        case WMR_KIND_I64: { int64_t v = (int64_t)strtoll(val, &end, 10); memcpy(p, &v, sizeof v); break; }
        case WMR_KIND_F32: {
            uint32_t bits = (uint32_t)strtoul(val, &end, 16);
            float v;
            memcpy(&v, &bits, sizeof v);
            memcpy(p, &v, sizeof v);
            break;
        }
        case WMR_KIND_CHAR: {
            uint8_t tmp[256];
            long n = parse_hex(val, tmp, sizeof tmp);
            if (n != (long)lf->length) return -1;
            memcpy(p, tmp, lf->length);
            return 0;
        }
        default: return -1;
        }
        return (end != NULL && (*end == '\0' || *end == ' ' || *end == '\n')) ? 0 : -1;
    }
    return -1;
}

static void cmd_decode(const char *hex)
{
    static uint8_t bytes[1 << 20];
    wmr_decoder_t dec;
    long n = parse_hex(hex, bytes, sizeof bytes);
    long i;
    if (n < 0) {
        printf("ERR hex\n");
        return;
    }
    wmr_decoder_init(&dec, &wmr_protocol);
    for (i = 0; i < n; ++i) {
        const wmr_frame_t *f = wmr_decoder_feed_byte(&dec, bytes[i]);
        wmr_msg_t msg;
        const wmr_msg_reflect_t *r;
        uint8_t wire[WMR_FRAME_WIRE_MAX];
        int w;
        if (f == NULL) continue;
        r = wmr_reflect_by_id(f->msg_id);
        if (r == NULL || wmr_msg_decode(f->msg_id, f->payload, f->payload_len, &msg) != 0) {
            printf("ERR accepted a frame that does not decode\n");
            continue;
        }
        printf("F %u %u %s", (unsigned)f->version, (unsigned)f->seq, r->name);
        print_fields(r, (const uint8_t *)&msg.u);
        printf("\n");
        w = wmr_msg_pack(&msg, f->seq, wire, sizeof wire);
        if (w < 0) {
            printf("R ERR %d\n", w);
        } else {
            printf("R ");
            print_hex(wire, (size_t)w);
            printf("\n");
        }
        if (f->trailer != NULL) {
            printf("G ");
            print_hex(f->trailer, WMR_FRAME_TRAILER_SIZE);
            printf("\n");
        }
    }
    printf("S %" PRIu32 " %" PRIu32 " %" PRIu32 " %" PRIu32 " %" PRIu32 " %" PRIu32 "\n",
           dec.stats.frames_ok, dec.stats.crc_errors, dec.stats.malformed, dec.stats.unknown_msg,
           dec.stats.version_errors, dec.stats.bytes_dropped);
}

static void cmd_encode(char *args)
{
    char *save = NULL;
    char *name = strtok_r(args, " \n", &save);
    char *seq_s = strtok_r(NULL, " \n", &save);
    char *tok;
    const wmr_msg_reflect_t *r;
    wmr_msg_t msg;
    uint8_t wire[WMR_FRAME_WIRE_MAX];
    uint8_t bad = 0;
    int w;
    wmr_error_code_t v;
    if (name == NULL || seq_s == NULL || (r = wmr_reflect_by_name(name)) == NULL) {
        printf("ERR usage\n");
        return;
    }
    memset(&msg, 0, sizeof msg);
    msg.msg_id = r->msg_id;
    while ((tok = strtok_r(NULL, " \n", &save)) != NULL) {
        char *eq = strchr(tok, '=');
        if (eq == NULL) {
            printf("ERR token %s\n", tok);
            return;
        }
        *eq = '\0';
        if (set_field(r, (uint8_t *)&msg.u, tok, eq + 1) != 0) {
            printf("ERR field %s\n", tok);
            return;
        }
    }
    w = wmr_msg_pack(&msg, (uint8_t)strtoul(seq_s, NULL, 10), wire, sizeof wire);
    if (w < 0) {
        printf("ERR pack %d\n", w);
        return;
    }
    printf("W ");
    print_hex(wire, (size_t)w);
    v = wmr_msg_validate(&msg, &bad);
    printf("\nV %d %u\n", (int)v, (unsigned)(v == WMR_ERROR_CODE_OK ? 0u : bad));
}

static void cmd_cobs(char op, const char *hex)
{
    static uint8_t in[40000];
    static uint8_t out[40000];
    long n = parse_hex(hex, in, sizeof in);
    int m;
    if (n < 0) {
        printf("ERR hex\n");
        return;
    }
    m = op == 'C' ? wmr_cobs_encode(in, (size_t)n, out, sizeof out)
                  : wmr_cobs_decode(in, (size_t)n, out, sizeof out);
    if (m < 0) {
        printf("%c ERR %d\n", op, m);
        return;
    }
    printf("%c ", op);
    print_hex(out, (size_t)m);
    printf("\n");
}

static void cmd_tables(void)
{
    unsigned id;
    size_t i;
    printf("H %u %08" PRIx32 "\n", (unsigned)WMR_PROTOCOL_VERSION, (uint32_t)WMR_DEFINITION_HASH);
    for (id = 0; id < 256u; ++id) {
        const wmr_msg_info_t *m = wmr_msg_info((uint8_t)id);
        if (m != NULL) {
            const wmr_msg_reflect_t *r = wmr_reflect_by_id((uint8_t)id);
            printf("M %u %s %u %08" PRIx32 " %u %u %u %u\n", (unsigned)m->id, r ? r->name : "?",
                   (unsigned)m->size, m->crc_extra, (unsigned)m->frozen, (unsigned)m->direction,
                   (unsigned)m->ports, (unsigned)m->at_rest);
        }
    }
    for (i = 0; i < WMR_PARAM_COUNT; ++i) {
        const wmr_param_info_t *p = &wmr_param_table[i];
        printf("Q %u %s %u %08" PRIx32 " %08" PRIx32 " %08" PRIx32 " %u %u %u\n", (unsigned)p->id,
               p->name, (unsigned)p->type, f32_bits(p->min), f32_bits(p->max),
               f32_bits(p->default_value), (unsigned)p->locked_while_moving,
               (unsigned)p->read_only, (unsigned)p->default_from_robot);
    }
}

int main(void)
{
    char *line = NULL;
    size_t cap = 0;
    ssize_t got;
    setvbuf(stdout, NULL, _IOFBF, 1 << 16);
    while ((got = getline(&line, &cap, stdin)) > 0) {
        char op = line[0];
        const char *rest = got > 1 ? line + 1 : "";
        switch (op) {
        case 'D': cmd_decode(rest); break;
        case 'E': cmd_encode(line + 1); break;
        case 'C':
        case 'U': cmd_cobs(op, rest); break;
        case 'K': {
            static uint8_t buf[40000];
            long n = parse_hex(rest, buf, sizeof buf);
            if (n < 0) printf("ERR hex\n");
            else printf("K %08" PRIx32 "\n", wmr_crc32c(buf, (size_t)n));
            break;
        }
        case 'P': {
            unsigned long id = 0, bits = 0;
            float v;
            uint32_t b32;
            if (sscanf(rest, "%lu %lx", &id, &bits) != 2) {
                printf("ERR usage\n");
                break;
            }
            b32 = (uint32_t)bits;
            memcpy(&v, &b32, sizeof v);
            printf("P %d\n", (int)wmr_param_check((uint8_t)id, v));
            break;
        }
        case 'T': cmd_tables(); break;
        case '\n': break;
        default: printf("ERR unknown command\n"); break;
        }
        printf(".\n");
        fflush(stdout);
    }
    free(line);
    return 0;
}
