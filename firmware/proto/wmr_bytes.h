/* Little-endian field access for the wmr codec, free of alignment and aliasing concerns on
 * every target: byte-wise, or on a little-endian target 16- and 32-bit values through memcpy (one
 * unaligned load or store on the Cortex-M4, whatever the optimisation level: the codec is built
 * with -Os, which kept four byte stores and a call per field). */
#ifndef WMR_BYTES_H
#define WMR_BYTES_H

#include <stdint.h>
#include <string.h>

static inline void wmr_put_u8(uint8_t *p, uint8_t v) { p[0] = v; }
static inline void wmr_put_i8(uint8_t *p, int8_t v) { p[0] = (uint8_t)v; }

#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define WMR_BYTES_LITTLE_ENDIAN 1
#else
#define WMR_BYTES_LITTLE_ENDIAN 0
#endif

static inline void wmr_put_u16(uint8_t *p, uint16_t v)
{
#if WMR_BYTES_LITTLE_ENDIAN
    memcpy(p, &v, sizeof v);
#else
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
#endif
}

static inline void wmr_put_u32(uint8_t *p, uint32_t v)
{
#if WMR_BYTES_LITTLE_ENDIAN
    memcpy(p, &v, sizeof v);
#else
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)(v >> 24);
#endif
}

static inline void wmr_put_u64(uint8_t *p, uint64_t v)
{
    wmr_put_u32(p, (uint32_t)(v & 0xFFFFFFFFu));
    wmr_put_u32(p + 4, (uint32_t)(v >> 32));
}

/* Conversions of negative values to unsigned types are defined (modulo 2^N). */
static inline void wmr_put_i16(uint8_t *p, int16_t v) { wmr_put_u16(p, (uint16_t)v); }
static inline void wmr_put_i32(uint8_t *p, int32_t v) { wmr_put_u32(p, (uint32_t)v); }
static inline void wmr_put_i64(uint8_t *p, int64_t v) { wmr_put_u64(p, (uint64_t)v); }

static inline void wmr_put_f32(uint8_t *p, float v)
{
    uint32_t bits;
    memcpy(&bits, &v, sizeof bits);
    wmr_put_u32(p, bits);
}

static inline uint8_t wmr_get_u8(const uint8_t *p) { return p[0]; }

static inline uint16_t wmr_get_u16(const uint8_t *p)
{
#if WMR_BYTES_LITTLE_ENDIAN
    uint16_t v;
    memcpy(&v, p, sizeof v);
    return v;
#else
    return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));
#endif
}

static inline uint32_t wmr_get_u32(const uint8_t *p)
{
#if WMR_BYTES_LITTLE_ENDIAN
    uint32_t v;
    memcpy(&v, p, sizeof v);
    return v;
#else
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
#endif
}

static inline uint64_t wmr_get_u64(const uint8_t *p)
{
    return (uint64_t)wmr_get_u32(p) | ((uint64_t)wmr_get_u32(p + 4) << 32);
}

/* Two's complement reinterpretation without implementation-defined conversions. */
static inline int8_t wmr_get_i8(const uint8_t *p)
{
    return p[0] < 0x80u ? (int8_t)p[0] : (int8_t)(-(int)(0xFFu - p[0]) - 1);
}

static inline int16_t wmr_get_i16(const uint8_t *p)
{
    uint16_t u = wmr_get_u16(p);
    return u < 0x8000u ? (int16_t)u : (int16_t)(-(int32_t)(0xFFFFu - u) - 1);
}

static inline int32_t wmr_get_i32(const uint8_t *p)
{
    uint32_t u = wmr_get_u32(p);
    return u < 0x80000000u ? (int32_t)u : (int32_t)(-(int64_t)(0xFFFFFFFFu - u) - 1);
}

static inline int64_t wmr_get_i64(const uint8_t *p)
{
    uint64_t u = wmr_get_u64(p);
    return u < 0x8000000000000000u ? (int64_t)u
                                   : -(int64_t)(0xFFFFFFFFFFFFFFFFu - u) - 1;
}

static inline float wmr_get_f32(const uint8_t *p)
{
    uint32_t bits = wmr_get_u32(p);
    float v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

#endif /* WMR_BYTES_H */
