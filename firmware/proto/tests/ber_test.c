/* Bit-error injection over a stream of frames.
 *
 *   ber_test <frames> <bit error rate> <seed> [stream.bin]
 *
 * Encodes random frames back to back (each between its own two 0x00 delimiters), flips every bit of
 * the stream independently with the given probability, feeds the result to one decoder, and
 * prints one JSON line:
 *   frames, bits, bits_flipped, accepted, corrupted_accepted (accepted frames that differ from
 *   what was sent, or that end where no frame ended), predicted_exact (frames whose own bytes,
 *   both delimiters included, were untouched: exactly those must come through, whatever happened
 *   to their neighbours), expected_ok (sum over frames of (1-p)^(8 * own wire bytes), from the
 *   frame lengths alone) and its standard deviation, decoder counters. With a fourth argument the
 *   corrupted stream is also written to that file (the Python decoder must count it alike). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame_gen.h"

typedef struct {
    size_t end;       /* index of the delimiter in the stream */
    uint8_t seq, msg_id, len;
    uint8_t payload[WMR_MAX_PAYLOAD];
    uint8_t hit;      /* a flipped bit in this frame's bytes (both delimiters included) */
} sent_t;

int main(int argc, char **argv)
{
    size_t frames, total = 0, k, i, flips = 0, predicted = 0, accepted = 0, corrupted = 0;
    double p, expected = 0.0, variance = 0.0;
    rng_t rng;
    uint8_t *stream;
    sent_t *sent;
    wmr_decoder_t dec;
    size_t next = 0; /* first sent frame whose delimiter has not been passed */

    if (argc != 4 && argc != 5) {
        fprintf(stderr, "usage: ber_test <frames> <ber> <seed> [stream.bin]\n");
        return 2;
    }
    frames = (size_t)strtoul(argv[1], NULL, 10);
    p = strtod(argv[2], NULL);
    rng.s = strtoull(argv[3], NULL, 10);
    stream = malloc(frames * WMR_FRAME_WIRE_MAX);
    sent = calloc(frames, sizeof *sent);
    if (stream == NULL || sent == NULL || frames == 0 || !(p >= 0.0 && p < 1.0)) {
        fprintf(stderr, "ber_test: bad arguments or out of memory\n");
        return 2;
    }
    for (k = 0; k < frames; ++k) {
        size_t len;
        uint8_t seq;
        const wmr_msg_info_t *info = random_frame(&rng, sent[k].payload, &len, &seq);
        int n = wmr_frame_encode(info->id, seq, sent[k].payload, len, stream + total,
                                 WMR_FRAME_WIRE_MAX);
        double q;
        if (n <= 0) {
            fprintf(stderr, "ber_test: encode failed\n");
            return 2;
        }
        sent[k].seq = seq;
        sent[k].msg_id = info->id;
        sent[k].len = (uint8_t)len;
        total += (size_t)n;
        sent[k].end = total - 1u;
        /* survives if its n bytes (both delimiters included) are clean */
        q = pow(1.0 - p, 8.0 * (double)n);
        expected += q;
        variance += q * (1.0 - q); /* frames share no bytes: independent */
    }
    /* flip bits: geometric gaps between flips */
    if (p > 0.0) {
        double log_q = log1p(-p);
        size_t bit = 0, nbits = total * 8u;
        for (;;) {
            double u = rng_unit(&rng);
            double gap = floor(log1p(-u) / log_q);
            if (gap >= (double)(nbits - bit)) break;
            bit += (size_t)gap;
            stream[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
            flips++;
            bit++;
            if (bit >= nbits) break;
        }
    }
    /* which frames were hit (a frame owns its bytes from its leading to its trailing delimiter) */
    {
        size_t start = 0;
        for (k = 0; k < frames; ++k) {
            /* compare with a clean re-encoding */
            uint8_t clean[WMR_FRAME_WIRE_MAX];
            int n = wmr_frame_encode(sent[k].msg_id, sent[k].seq, sent[k].payload, sent[k].len,
                                     clean, sizeof clean);
            sent[k].hit = (uint8_t)(memcmp(clean, stream + start, (size_t)n) != 0);
            start = sent[k].end + 1u;
        }
        for (k = 0; k < frames; ++k) {
            if (!sent[k].hit) {
                predicted++; /* its leading delimiter ends whatever the previous frame became */
            }
        }
    }
    if (argc == 5) {
        FILE *fh = fopen(argv[4], "wb");
        if (fh == NULL || fwrite(stream, 1, total, fh) != total || fclose(fh) != 0) {
            fprintf(stderr, "ber_test: cannot write %s\n", argv[4]);
            return 2;
        }
    }
    wmr_decoder_init(&dec, &wmr_protocol);
    for (i = 0; i < total; ++i) {
        const wmr_frame_t *f = wmr_decoder_feed_byte(&dec, stream[i]);
        while (next < frames && sent[next].end < i) next++;
        if (f == NULL) continue;
        accepted++;
        if (next >= frames || sent[next].end != i || f->seq != sent[next].seq ||
            f->msg_id != sent[next].msg_id || f->payload_len != sent[next].len ||
            memcmp(f->payload, sent[next].payload, sent[next].len) != 0) {
            corrupted++;
        } else if (sent[next].hit) {
            corrupted++; /* its bytes were changed, yet it passed */
        }
    }
    printf("{\"frames\": %zu, \"ber\": %g, \"bits\": %zu, \"bits_flipped\": %zu, "
           "\"accepted\": %zu, \"corrupted_accepted\": %zu, \"predicted_exact\": %zu, "
           "\"expected_ok\": %.3f, \"expected_sd\": %.3f, \"frames_ok\": %u, \"crc_errors\": %u, "
           "\"malformed\": %u, \"unknown_msg\": %u, \"version_errors\": %u, "
           "\"bytes_dropped\": %u}\n",
           frames, p, total * 8u, flips, accepted, corrupted, predicted, expected, sqrt(variance),
           (unsigned)dec.stats.frames_ok, (unsigned)dec.stats.crc_errors,
           (unsigned)dec.stats.malformed, (unsigned)dec.stats.unknown_msg,
           (unsigned)dec.stats.version_errors, (unsigned)dec.stats.bytes_dropped);
    free(stream);
    free(sent);
    return 0;
}
