#include "nn_gains.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "gain_mlp.h"
#include "wmr_math.h"

#ifndef WMR_GAIN_MLP_FLOAT
/* ---- the integer kernel (docs/firmware.md; the Python twin is host/wmrfil/learn/gain_kernel.py) ----
 * Activations are int16 a = (sigmoid(z) - 0.5) 2^16, weights int16 (two per word), accumulators
 * int32 that the export proves cannot overflow. On a core with the DSP extension (Cortex-M4) the
 * dot products use SMLAD / SMLAWB / SMLAWT and LDM blocks; elsewhere the same sums in portable C
 * (tests/firmware checks that both give the same gains, bit for bit). */
#if defined(__ARM_FEATURE_DSP) && defined(__GNUC__)
#define WMR_NN_DSP 1
#include <arm_acle.h>
#else
#define WMR_NN_DSP 0
#endif

#if defined(__GNUC__)
#define WMR_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define WMR_ALWAYS_INLINE inline
#endif

typedef union {
    int16_t a[GAIN_MLP_N_HIDDEN];
    uint32_t word; /* cppcheck-suppress unusedStructMember ; word alignment: the kernel reads int16 pairs */
} activations_t;

#if GAIN_MLP_N_HIDDEN != 50
#error "dot50 assumes 50 hidden units (25 words, 5 LDM blocks of 5)"
#endif

/* The low and high int16 of a weight pair word (generated/gain_mlp.h: low half first). */
static inline int32_t pair_lo(int32_t w)
{
    return (int16_t)(uint16_t)((uint32_t)w & 0xffffu);
}
static inline int32_t pair_hi(int32_t w)
{
    return (int16_t)(uint16_t)((uint32_t)w >> 16);
}

/* acc + sum_j w_j a_j over 50 int16 pairs (25 words at *w); *w moves on past them */
static WMR_ALWAYS_INLINE int32_t dot50(const int32_t **w, const int16_t *a, int32_t acc)
{
#if WMR_NN_DSP
    const int32_t *wp = *w;
    const int16_t *ap = a;
    /* 5 blocks: 5 weight words and 5 activation words in one LDM each, 5 SMLADs (10 MACs) */
#define WMR_DOT_BLOCK                                                                            \
    "ldmia %1!, {r4-r8}\n\t"                                                                     \
    "ldmia %2!, {r9-r12, r14}\n\t"                                                               \
    "smlad %0, r4, r9, %0\n\t"                                                                   \
    "smlad %0, r5, r10, %0\n\t"                                                                  \
    "smlad %0, r6, r11, %0\n\t"                                                                  \
    "smlad %0, r7, r12, %0\n\t"                                                                  \
    "smlad %0, r8, r14, %0\n\t"
    /* the arrays are read through the pointers: a "memory" clobber keeps the stores before */
    __asm__(WMR_DOT_BLOCK WMR_DOT_BLOCK WMR_DOT_BLOCK WMR_DOT_BLOCK WMR_DOT_BLOCK
            : "+r"(acc), "+r"(wp), "+r"(ap)
            :
            : "r4", "r5", "r6", "r7", "r8", "r9", "r10", "r11", "r12", "r14", "memory");
#undef WMR_DOT_BLOCK
    *w = wp;
    return acc;
#else
    const int32_t *row = *w;
    for (size_t j = 0; j < GAIN_MLP_N_HIDDEN / 2u; j++) {
        acc += pair_lo(row[j]) * (int32_t)a[2u * j] + pair_hi(row[j]) * (int32_t)a[2u * j + 1u];
    }
    *w = row + GAIN_MLP_N_HIDDEN / 2u;
    return acc;
#endif
}

#ifndef GAIN_MLP_PAIRED_ROWS
#define GAIN_MLP_PAIRED_ROWS 0 /* a header from before the paired format: one row at a time */
#endif

#if GAIN_MLP_PAIRED_ROWS
/* The low byte of a halfword, sign-extended (SXTB16 on the M4), without an implementation-defined
 * conversion: h = 2^8 q_hi + q_lo with |q| <= 127, so this is q_lo. */
static inline int32_t low_byte(int32_t h)
{
    const int32_t b = (int32_t)((uint32_t)h & 0xffu);
    return b - ((b & 0x80) << 1);
}

/* Two rows of a 50-input layer from one pair of the stream (export.py pair_stream): B_lo, the
 * 64-bit start 2^8 B_hi + B_lo, 25 words of halfwords h_j = 2^8 q_hi,j + q_lo,j, then M_lo, M_hi.
 * sum a_j h_j = 2^8 S_hi + S_lo in 64 bits (SMLALD), S_lo from the low bytes (SXTB16, SMLAD), and
 * S_hi = (the first - S_lo) / 2^8 exactly: the sums the int16 stream gives. *w moves past the 28
 * words before M_lo. */
static inline void dot50_pair(const int32_t **w, const int16_t *a, int32_t *acc_lo, int32_t *acc_hi)
{
    const int32_t *p = *w;
    int32_t lo = p[0];
    int64_t both = (int64_t)(((uint64_t)(uint32_t)p[2] << 32) | (uint64_t)(uint32_t)p[1]);
    p += 3;
    for (size_t j = 0; j < GAIN_MLP_N_HIDDEN / 2u; j++) {
        const int32_t h0 = pair_lo(p[j]);
        const int32_t h1 = pair_hi(p[j]);
        both += (int64_t)(h0 * (int32_t)a[2u * j]) + (int64_t)(h1 * (int32_t)a[2u * j + 1u]);
        lo += low_byte(h0) * (int32_t)a[2u * j] + low_byte(h1) * (int32_t)a[2u * j + 1u];
    }
    *w = p + GAIN_MLP_N_HIDDEN / 2u;
    *acc_lo = lo;
    /* an exact multiple of 2^8; >> of a negative value is arithmetic in GCC, as elsewhere here */
    *acc_hi = (int32_t)((both - lo) >> 8);
}
#endif

/* acc + floor(x_lo lo(w) / 2^16) + floor(x_hi hi(w) / 2^16): SMLAWB, SMLAWT */
static WMR_ALWAYS_INLINE int32_t smlaw_pair(int32_t x_lo, int32_t x_hi, int32_t w, int32_t acc)
{
#if WMR_NN_DSP
    return __smlawt(x_hi, w, __smlawb(x_lo, w, acc));
#else
    acc += (int32_t)(((int64_t)x_lo * pair_lo(w)) >> 16);
    return acc + (int32_t)(((int64_t)x_hi * pair_hi(w)) >> 16);
#endif
}

/* The activation from a row's accumulator: t = floor(acc mult / 2^shift) = z 2^16, clamped to
 * the table's [-16, 16), then the sigmoid table linearly interpolated (2^SIG_STEP_BITS steps per unit of z: gain_kernel.py). */
static WMR_ALWAYS_INLINE int16_t activation(int32_t acc, int32_t mult, int shift)
{
    int32_t t;
#if WMR_NN_DSP
    if (shift >= 32) {
        /* SMMUL's high word is floor(acc mult / 2^32); SSAT's shift takes the rest, and its
         * saturation to [-2^20, 2^20 - 1] the clamp: two instructions (shift is a constant) */
        const int32_t high = (int32_t)(((int64_t)acc * mult) >> 32);
        __asm__("ssat %0, #21, %1, asr %2" : "=r"(t) : "r"(high), "i"(shift - 32));
    } else {
        t = (int32_t)(((int64_t)acc * mult) >> shift);
        __asm__("ssat %0, #21, %1" : "=r"(t) : "r"(t)); /* [-2^20, 2^20 - 1] in one instruction */
    }
#else
    t = (int32_t)(((int64_t)acc * mult) >> shift);
    t = (t < -GAIN_MLP_T_LIMIT) ? -GAIN_MLP_T_LIMIT : ((t >= GAIN_MLP_T_LIMIT) ? GAIN_MLP_T_LIMIT - 1 : t);
#endif
    /* k = floor(t / 2^SIG_FRAC_BITS) indexes from the table's middle (z = 0): the same entries as
     * (t + 2^20) >> SIG_FRAC_BITS from its start, one addition fewer; f = t mod 2^SIG_FRAC_BITS */
    const int16_t *mid = &gain_mlp_sigmoid[(GAIN_MLP_SIG_ENTRIES - 1) / 2];
    /* >> of a negative value: arithmetic in GCC (its manual, "Integers implementation"), as the
     * requantisation above relies on too; the twin's numpy >> is the same floor */
    /* cppcheck-suppress shiftNegativeLHS */
    const int32_t k = t >> GAIN_MLP_SIG_FRAC_BITS;
    const int32_t f = (int32_t)((uint32_t)t & ((1u << GAIN_MLP_SIG_FRAC_BITS) - 1u));
#if WMR_NN_DSP
    /* Both entries in one (unaligned) word load (the M4 is little-endian): pair = hi:lo. The
     * rotated word minus pair has hi - lo in its low half (one RSB), SMULBB multiplies the low
     * halves, and pair + the product / 2^12 has lo + floor((hi - lo) f / 2^12) in its low half,
     * the only half the int16 result keeps: three instructions for the interpolation. */
    uint32_t pair;
    memcpy(&pair, &mid[k], sizeof pair);
    const uint32_t step = ((pair >> 16) | (pair << 16)) - pair;
    int32_t product;
    __asm__("smulbb %0, %1, %2" : "=r"(product) : "r"(step), "r"(f));
    const int32_t scaled = product >> GAIN_MLP_SIG_FRAC_BITS;
    return (int16_t)(uint16_t)((pair + (uint32_t)scaled) & 0xffffu);
#else
    const int32_t lo = mid[k];
    const int32_t step = mid[k + 1] - lo;
    return (int16_t)(lo + ((step * f) >> GAIN_MLP_SIG_FRAC_BITS));
#endif
}
#if (2 << 20) != 2 * GAIN_MLP_T_LIMIT || (GAIN_MLP_SIG_ENTRIES - 1) << GAIN_MLP_SIG_FRAC_BITS != 2 * GAIN_MLP_T_LIMIT
#error "the sigmoid table's range does not match the kernel's clamp"
#endif

#if WMR_NN_DSP
/* The layers' row loops in assembly on the M4: GCC keeps the output pointer on the stack and
 * reloads constants around the LDM blocks, which cost 5-7 instructions a row (docs/firmware.md).
 * The same arithmetic as dot50 / smlaw_pair + activation() (the C of the portable build), so the
 * gains are the same bits (tests/firmware/test_tick_gate.py: nn_hash). The table's and the
 * stream's end addresses come from the literal pool (LDR =): every register is in use. */
#define WMR_NN_ASM_LAYERS (GAIN_MLP_SHIFT2 > 32 && GAIN_MLP_SHIFT3 > 32)
#define WMR_NN_STR(x) #x
#define WMR_NN_XSTR(x) WMR_NN_STR(x)
#define WMR_NN_FRAC WMR_NN_XSTR(GAIN_MLP_SIG_FRAC_BITS) /* the table's fraction bits, as text */
/* t from the 64-bit product in r5 (low) : r14 (high) into r5, saturated to 21 bits */
#if GAIN_MLP_SHIFT1 > 32
#define WMR_NN_REQUANT1 "ssat r5, #21, r14, asr %[s1]\n\t"
#define WMR_NN_S1 (GAIN_MLP_SHIFT1 - 32)
#elif GAIN_MLP_SHIFT1 == 32
#define WMR_NN_REQUANT1 "ssat r5, #21, r14\n\t"
#define WMR_NN_S1 1
#else
#define WMR_NN_REQUANT1 "lsr r5, r5, %[s1]\n\torr r5, r5, r14, lsl %[s1c]\n\tssat r5, #21, r5\n\t"
#define WMR_NN_S1 GAIN_MLP_SHIFT1
#endif
/* the sigmoid of t (t in %0, table middle in %1; scratch %2, %3) stored through out, as activation() */
#define WMR_NN_SIGMOID(t, tbl, x, y)                                                              \
    "asr " y ", " t ", #" WMR_NN_FRAC "\n\t"                                                    \
    "ldr " y ", [" tbl ", " y ", lsl #1]\n\t"                                                    \
    "ubfx " t ", " t ", #0, #" WMR_NN_FRAC "\n\t"                                               \
    "rsb " x ", " y ", " y ", ror #16\n\t"                                                       \
    "smulbb " x ", " x ", " t "\n\t"                                                             \
    "add " y ", " y ", " x ", asr #" WMR_NN_FRAC "\n\t"                                         \
    "strh " y ", [%[op]], #2\n\t"

__attribute__((noinline)) static void layer1_rows(const int32_t xq[GAIN_MLP_N_INPUTS], int16_t h1[GAIN_MLP_N_HIDDEN])
{
    const int32_t *wp = gain_mlp_layer1;
    int16_t *op = h1;
    /* per row: LDM {B, w01, w23, w45, M}, six SMLAWx, requantise, the sigmoid: 23 instructions */
    __asm__ volatile("1:\n\t"
                     "ldmia %[wp]!, {r4, r5, r6, r8, r14}\n\t"
                     "smlawb r4, %[x0], r5, r4\n\t"
                     "smlawt r4, %[x1], r5, r4\n\t"
                     "smlawb r4, %[x2], r6, r4\n\t"
                     "smlawt r4, %[x3], r6, r4\n\t"
                     "smlawb r4, %[x4], r8, r4\n\t"
                     "smlawt r4, %[x5], r8, r4\n\t"
                     "smull r5, r14, r4, r14\n\t" WMR_NN_REQUANT1
                     "ldr r6, =%c[tbl]\n\t" WMR_NN_SIGMOID("r5", "r6", "r4", "r8")
                     "ldr r4, =%c[end]\n\t"
                     "cmp %[wp], r4\n\t"
                     "bne 1b\n\t"
                     : [wp] "+r"(wp), [op] "+r"(op)
                     : [x0] "r"(xq[0]), [x1] "r"(xq[1]), [x2] "r"(xq[2]), [x3] "r"(xq[3]),
                       [x4] "r"(xq[4]), [x5] "r"(xq[5]),
                       [tbl] "i"(&gain_mlp_sigmoid[(GAIN_MLP_SIG_ENTRIES - 1) / 2]),
                       [end] "i"(gain_mlp_layer1 + 5 * GAIN_MLP_N_HIDDEN),
                       [s1] "i"(WMR_NN_S1), [s1c] "i"(32 - WMR_NN_S1)
                     : "r4", "r5", "r6", "r8", "r14", "cc", "memory");
}

/* rows of a 50-input layer: per row B, 25 weight pairs in 5 LDM + SMLAD blocks, M, requantise
 * (SSAT takes the shift beyond 32), the sigmoid: 52 instructions */
#define WMR_NN_BLOCK                                                                               \
    "ldmia %[wp]!, {r4-r8}\n\t"                                                                    \
    "ldmia %[ap]!, {r9-r12, r14}\n\t"                                                              \
    "smlad %[acc], r4, r9, %[acc]\n\t"                                                             \
    "smlad %[acc], r5, r10, %[acc]\n\t"                                                            \
    "smlad %[acc], r6, r11, %[acc]\n\t"                                                            \
    "smlad %[acc], r7, r12, %[acc]\n\t"                                                            \
    "smlad %[acc], r8, r14, %[acc]\n\t"
#define WMR_NN_DENSE50(stream, in, out, rows, shift)                                                \
    do {                                                                                           \
        const int32_t *wp = (stream);                                                              \
        const int16_t *ap = (in);                                                                  \
        int16_t *op = (out);                                                                       \
        int32_t acc;                                                                               \
        __asm__ volatile("1:\n\t"                                                                  \
                         "ldr %[acc], [%[wp]], #4\n\t" WMR_NN_BLOCK WMR_NN_BLOCK WMR_NN_BLOCK     \
                             WMR_NN_BLOCK WMR_NN_BLOCK                                             \
                         "sub %[ap], %[ap], #100\n\t"                                              \
                         "ldr r4, [%[wp]], #4\n\t"                                                 \
                         "smull r5, r6, %[acc], r4\n\t"                                            \
                         "ssat r6, #21, r6, asr %[s]\n\t"                                          \
                         "ldr r7, =%c[tbl]\n\t" WMR_NN_SIGMOID("r6", "r7", "r5", "r8")            \
                         "ldr r4, =%c[end]\n\t"                                                    \
                         "cmp %[wp], r4\n\t"                                                       \
                         "bne 1b\n\t"                                                              \
                         : [acc] "=&r"(acc), [wp] "+r"(wp), [ap] "+r"(ap), [op] "+r"(op)           \
                         : [tbl] "i"(&gain_mlp_sigmoid[(GAIN_MLP_SIG_ENTRIES - 1) / 2]),          \
                           [end] "i"((stream) + 27 * (rows)), [s] "i"((shift) - 32)                \
                         : "r4", "r5", "r6", "r7", "r8", "r9", "r10", "r11", "r12", "r14", "cc",   \
                           "memory");                                                              \
    } while (0)

/* Two rows of a 50-input layer from one pair of the paired stream (dot50_pair in C), then both
 * activations: per input-pair word SMLALD (2^8 S_hi + S_lo, 64 bits), SXTB16 (the lo row's
 * bytes), SMLAD (S_lo); 118 instructions a pair, 59 a row (52 with int16 weights). The registers
 * are fixed (the LDM lists must ascend): the stream in r0, the activations in r1, the output in r2,
 * S_lo in r3, the 64-bit sum in r4:r5, the blocks in r6-r12, r14. */
#define WMR_NN_PBLOCK                                                                              \
    "ldmia r1!, {r6, r7, r8, r9}\n\t"                                                              \
    "ldmia r0!, {r10, r11, r12, r14}\n\t"                                                          \
    "smlald r4, r5, r6, r10\n\t"                                                                  \
    "sxtb16 r10, r10\n\t"                                                                         \
    "smlad r3, r6, r10, r3\n\t"                                                                   \
    "smlald r4, r5, r7, r11\n\t"                                                                  \
    "sxtb16 r11, r11\n\t"                                                                         \
    "smlad r3, r7, r11, r3\n\t"                                                                   \
    "smlald r4, r5, r8, r12\n\t"                                                                  \
    "sxtb16 r12, r12\n\t"                                                                         \
    "smlad r3, r8, r12, r3\n\t"                                                                   \
    "smlald r4, r5, r9, r14\n\t"                                                                  \
    "sxtb16 r14, r14\n\t"                                                                         \
    "smlad r3, r9, r14, r3\n\t"
#if GAIN_MLP_PAIRED_ROWS
#if GAIN_MLP_SHIFT2 != GAIN_MLP_SHIFT3
#error "the paired layers share one shift (export.py quantise)"
#endif
/* One function for layers 2 and 3 (flash: the loop is about 420 bytes), called with the stream in
 * r0, the activations in r1, the output in r2 and the stream's end in r3, which goes on the stack
 * (every register is in use in the loop). */
__attribute__((noinline)) static void dense50_pairs_asm(const int32_t *stream, const int16_t *in, int16_t *out,
                                                        const int32_t *end)
{
    register const int32_t *wp __asm__("r0") = stream;
    register const int16_t *ap __asm__("r1") = in;
    register int16_t *op __asm__("r2") = out;
    register const int32_t *stop __asm__("r3") = end;
    __asm__ volatile("push {r3}\n\t"
                     "1:\n\t"
                     "ldmia r0!, {r3, r4, r5}\n\t" WMR_NN_PBLOCK WMR_NN_PBLOCK WMR_NN_PBLOCK WMR_NN_PBLOCK
                         WMR_NN_PBLOCK WMR_NN_PBLOCK
                     "ldr r6, [r1], #4\n\t"
                     "ldr r10, [r0], #4\n\t"
                     "smlald r4, r5, r6, r10\n\t"
                     "sxtb16 r10, r10\n\t"
                     "smlad r3, r6, r10, r3\n\t"
                     "subs r4, r4, r3\n\t"
                     "sbc r5, r5, r3, asr #31\n\t"
                     "lsr r4, r4, #8\n\t"
                     "orr r4, r4, r5, lsl #24\n\t"
                     "ldmia r0!, {r6, r7}\n\t"
                     "smull r8, r9, r3, r6\n\t"
                     "ssat r9, #21, r9, asr %[s]\n\t"
                     "ldr r10, =%c[tbl]\n\t" WMR_NN_SIGMOID("r9", "r10", "r8", "r11")
                     "smull r8, r9, r4, r7\n\t"
                     "ssat r9, #21, r9, asr %[s]\n\t" WMR_NN_SIGMOID("r9", "r10", "r8", "r11")
                     "sub r1, r1, #100\n\t"
                     "ldr r11, [sp]\n\t"
                     "cmp r0, r11\n\t"
                     "bne 1b\n\t"
                     "add sp, sp, #4\n\t"
                     : "+r"(wp), "+r"(ap), [op] "+r"(op), "+r"(stop)
                     : [tbl] "i"(&gain_mlp_sigmoid[(GAIN_MLP_SIG_ENTRIES - 1) / 2]), [s] "i"(GAIN_MLP_SHIFT2 - 32)
                     : "r4", "r5", "r6", "r7", "r8", "r9", "r10", "r11", "r12", "r14", "cc", "memory");
}
#define WMR_NN_DENSE50_PAIRS(stream, in, out, rows, shift)                                          \
    dense50_pairs_asm((stream), (in), (out), (stream) + 30 * ((rows) / 2))
#endif
#else
#define WMR_NN_ASM_LAYERS 0
#endif

/* h1 = sigmoid(L1 x_n): x_q = x_n 2^26 (int32); each row of the stream is B, three weight pairs
 * and M (5 words) */
static void layer1(const float x_n[GAIN_MLP_N_INPUTS], int16_t h1[GAIN_MLP_N_HIDDEN])
{
    /* x_q = x_n 2^26 truncated, saturated to int32 (|x_n| from 32 on): exact, power-of-two scale */
    int32_t xq[GAIN_MLP_N_INPUTS];
    for (size_t j = 0; j < GAIN_MLP_N_INPUTS; j++) {
        float v = x_n[j];
#if WMR_NN_DSP && GAIN_MLP_INPUT_FRAC_BITS == 26 /* INPUT_LIMIT is 2^(31 - 26): gain_kernel.py */
        /* VCVT to fixed point truncates and saturates in one instruction */
        __asm__("vcvt.s32.f32 %0, %0, #26" : "+t"(v));
        memcpy(&xq[j], &v, sizeof xq[j]);
#else
        xq[j] = (v >= GAIN_MLP_INPUT_LIMIT)
                    ? INT32_MAX
                    : ((v <= -GAIN_MLP_INPUT_LIMIT) ? INT32_MIN
                                                    : (int32_t)(v * (float)(1L << GAIN_MLP_INPUT_FRAC_BITS)));
#endif
    }
#if WMR_NN_ASM_LAYERS
    layer1_rows(xq, h1);
#else
    const int32_t *row = gain_mlp_layer1;
    for (size_t i = 0; i < GAIN_MLP_N_HIDDEN; i++, row += 5) {
        int32_t acc = smlaw_pair(xq[0], xq[1], row[1], row[0]);
        acc = smlaw_pair(xq[2], xq[3], row[2], acc);
        acc = smlaw_pair(xq[4], xq[5], row[3], acc);
        h1[i] = activation(acc, row[4], GAIN_MLP_SHIFT1);
    }
#endif
}
#if GAIN_MLP_N_INPUTS != 6
#error "layer1 is written for 6 inputs"
#endif

/* layers 2 and 3: each row of the stream is B, 25 weight pairs and M (27 words) */
#if GAIN_MLP_PAIRED_ROWS && !WMR_NN_ASM_LAYERS
/* layers 2 and 3 with 8-bit weights: two rows at a time (30 words a pair: dot50_pair) */
static void dense50_pairs(const int32_t *w, const int16_t *in, int16_t *out, size_t rows, int shift)
{
    for (size_t i = 0; i < rows; i += 2) {
        int32_t acc_lo;
        int32_t acc_hi;
        dot50_pair(&w, in, &acc_lo, &acc_hi);
        out[i] = activation(acc_lo, w[0], shift);
        out[i + 1] = activation(acc_hi, w[1], shift);
        w += 2;
    }
}
#if GAIN_MLP_N_OUTPUTS % 2 || GAIN_MLP_N_HIDDEN % 2
#error "the paired layers need an even number of rows"
#endif
#endif

/* Layers 2 and 3: `rows` sigmoid units over the 50 activations `in`, from one weight stream,
 * with the kernel the build has (assembly or C, rows paired or one at a time). */
#if WMR_NN_ASM_LAYERS && GAIN_MLP_PAIRED_ROWS
#define DENSE50_LAYER WMR_NN_DENSE50_PAIRS
#elif GAIN_MLP_PAIRED_ROWS
#define DENSE50_LAYER dense50_pairs
#elif WMR_NN_ASM_LAYERS
#define DENSE50_LAYER WMR_NN_DENSE50
#else
#define DENSE50_LAYER dense50_rows
static void dense50_rows(const int32_t *w, const int16_t *in, int16_t *out, size_t rows, int shift)
{
    for (size_t i = 0; i < rows; i++) {
        const int32_t bias = *w++;
        const int32_t acc = dot50(&w, in, bias);
        out[i] = activation(acc, *w++, shift);
    }
}
#endif

/* unit_i = sigmoid(L3 sigmoid(L2 sigmoid(L1 x_n))) */
static void network(const float x_n[GAIN_MLP_N_INPUTS], float unit[GAIN_MLP_N_OUTPUTS])
{
    activations_t h1;
    activations_t h2;
    int16_t out[GAIN_MLP_N_OUTPUTS];
    layer1(x_n, h1.a);
    DENSE50_LAYER(gain_mlp_layer2, h1.a, h2.a, GAIN_MLP_N_HIDDEN, GAIN_MLP_SHIFT2);
    DENSE50_LAYER(gain_mlp_layer3, h2.a, out, GAIN_MLP_N_OUTPUTS, GAIN_MLP_SHIFT3);
    for (size_t i = 0; i < GAIN_MLP_N_OUTPUTS; i++) {
        unit[i] = 0.5f + (float)out[i] * (1.0f / (float)GAIN_MLP_ACT_ONE);
    }
}
#else
/* ---- the float build (-DWMR_GAIN_MLP_FLOAT): float weights, float sigmoids ----
 * The dense layers are 97 % of the inference's multiply-adds: let GCC unroll their loops. */
#if defined(__GNUC__) && !defined(__clang__)
#define WMR_UNROLLED __attribute__((optimize("unroll-loops")))
#else
#define WMR_UNROLLED
#endif

#if GAIN_MLP_N_INPUTS != WMR_NN_GAINS_N_INPUTS || GAIN_MLP_N_OUTPUTS != WMR_NN_GAINS_N_OUTPUTS
#error "generated/gain_mlp.h does not have the 6 inputs and 2 outputs nn_gains.h promises"
#endif

/* 1 / (1 + exp(-x)): about 25 instructions where tanhf took several times that (docs/bench.md). */
static float sigmoid(float x)
{
    return 1.0f / (1.0f + wmr_expf(-x));
}

/* out_i = sigmoid(b_i + sum_j w_ij in_j) */
WMR_UNROLLED static void dense_sigmoid(const float *w, const float *b, const float *in, size_t n_in,
                          float *out, size_t n_out)
{
    for (size_t i = 0; i < n_out; i++) {
        float acc = b[i];
        const float *row = &w[i * n_in];
        for (size_t j = 0; j < n_in; j++) {
            acc += row[j] * in[j];
        }
        out[i] = sigmoid(acc);
    }
}

static void network(const float x_n[GAIN_MLP_N_INPUTS], float unit[GAIN_MLP_N_OUTPUTS])
{
    float h1[GAIN_MLP_N_HIDDEN];
    float h2[GAIN_MLP_N_HIDDEN];
    dense_sigmoid(gain_mlp_w1_f, gain_mlp_b1_f, x_n, GAIN_MLP_N_INPUTS, h1, GAIN_MLP_N_HIDDEN);
    dense_sigmoid(gain_mlp_w2_f, gain_mlp_b2_f, h1, GAIN_MLP_N_HIDDEN, h2, GAIN_MLP_N_HIDDEN);
    dense_sigmoid(gain_mlp_w3_f, gain_mlp_b3_f, h2, GAIN_MLP_N_HIDDEN, unit, GAIN_MLP_N_OUTPUTS);
}
#endif

bool wmr_nn_gains_infer(const float inputs[WMR_NN_GAINS_N_INPUTS],
                        float gains[WMR_NN_GAINS_N_OUTPUTS])
{
    float x[GAIN_MLP_N_INPUTS];
    float unit[GAIN_MLP_N_OUTPUTS];
    bool finite = true;
    for (size_t j = 0; j < GAIN_MLP_N_INPUTS; j++) {
        finite = finite && isfinite(inputs[j]);
        x[j] = (inputs[j] - gain_mlp_input_mean[j]) / gain_mlp_input_std[j];
    }
    if (!finite) { /* before the network: a NaN must not reach the integer conversions */
        for (size_t i = 0; i < GAIN_MLP_N_OUTPUTS; i++) {
            gains[i] = gain_mlp_gain_min[i];
        }
        return false;
    }
    network(x, unit);
    for (size_t i = 0; i < GAIN_MLP_N_OUTPUTS; i++) {
        const float low = gain_mlp_gain_min[i];
        const float high = gain_mlp_gain_max[i];
        const float k = low + (high - low) * unit[i];
        /* a NaN fails both tests and ends at low; rounding cannot leave the range either */
        gains[i] = (k > low) ? ((k < high) ? k : high) : low;
    }
    return true;
}

void wmr_nn_gains_range(float low[WMR_NN_GAINS_N_OUTPUTS], float high[WMR_NN_GAINS_N_OUTPUTS])
{
    for (size_t i = 0; i < GAIN_MLP_N_OUTPUTS; i++) {
        low[i] = gain_mlp_gain_min[i];
        high[i] = gain_mlp_gain_max[i];
    }
}

int wmr_nn_gains_weight_bits(void)
{
#ifdef WMR_GAIN_MLP_FLOAT
    return 32;
#else
    return GAIN_MLP_WEIGHT_BITS;
#endif
}
