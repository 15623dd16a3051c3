/* Line-oriented driver of the crypto module for the pytest checks against hashlib (one process,
 * many cases). Commands, one per line, fields separated by spaces, bytes as hex ("-" empty):
 *
 *   H outlen key personal chunk msg    BLAKE2s digest (updates of `chunk` bytes; 0 = one call)
 *   P outlen key personal chunk msg    the same through wmr_blake2s_prekey (msg must be non-empty)
 *   T key link_id timestamp frame      the signed link's tag (wmr_sig_tag)
 *   K key epoch                        a fresh verifier (wmr_sig_verifier_init)
 *   V frame trailer                    its verdict (wmr_sig_verdict_t as a number)
 *   S                                  the verifier's counters
 *
 * Each answers one line; a malformed command answers "error". */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hexio.h"
#include "wmr_blake2s.h"
#include "wmr_sign.h"

#define LINE_MAX_CHARS 8192
#define BYTES_MAX 4000u

static void digest(char *args, bool prekey)
{
    char *outlen_s = strtok(args, " ");
    char *key_s = strtok(NULL, " ");
    char *personal_s = strtok(NULL, " ");
    char *chunk_s = strtok(NULL, " ");
    char *msg_s = strtok(NULL, " \n");
    static uint8_t msg[BYTES_MAX];
    uint8_t key[64], personal[16], out[WMR_BLAKE2S_OUT_MAX];
    if (msg_s == NULL) {
        printf("error\n");
        return;
    }
    const long keylen = hex_decode(key_s, key, sizeof key);
    const long plen = hex_decode(personal_s, personal, sizeof personal);
    const long mlen = hex_decode(msg_s, msg, sizeof msg);
    const size_t outlen = (size_t)strtoul(outlen_s, NULL, 10);
    size_t chunk = (size_t)strtoul(chunk_s, NULL, 10);
    wmr_blake2s_t s;
    if (keylen < 0 || mlen < 0 || (plen != 0 && plen != 8) ||
        !wmr_blake2s_init(&s, outlen, keylen > 0 ? key : NULL, (size_t)keylen,
                          plen == 8 ? personal : NULL) ||
        (prekey && mlen == 0)) {
        printf("error\n");
        return;
    }
    if (prekey) {
        wmr_blake2s_prekey(&s);
    }
    chunk = chunk == 0u ? (size_t)mlen : chunk;
    for (size_t at = 0u; at < (size_t)mlen; at += chunk) {
        const size_t n = (size_t)mlen - at < chunk ? (size_t)mlen - at : chunk;
        wmr_blake2s_update(&s, &msg[at], n);
    }
    wmr_blake2s_final(&s, out);
    hex_print(out, outlen);
}

static bool key_arg(const char *text, uint8_t key[WMR_SIG_KEY_SIZE])
{
    return text != NULL && hex_decode(text, key, WMR_SIG_KEY_SIZE) == (long)WMR_SIG_KEY_SIZE;
}

int main(void)
{
    static char line[LINE_MAX_CHARS];
    static wmr_sig_verifier_t verifier;
    static uint8_t frame[BYTES_MAX];
    bool have_verifier = false;
    setvbuf(stdout, NULL, _IOLBF, 0);
    while (fgets(line, sizeof line, stdin) != NULL) {
        char *cmd = strtok(line, " \n");
        char *rest = strtok(NULL, "\n");
        if (cmd == NULL) {
            continue;
        }
        if ((strcmp(cmd, "H") == 0 || strcmp(cmd, "P") == 0) && rest != NULL) {
            digest(rest, cmd[0] == 'P');
        } else if (strcmp(cmd, "T") == 0 && rest != NULL) {
            uint8_t key[WMR_SIG_KEY_SIZE], tag[WMR_SIG_TAG_SIZE];
            const char *key_s = strtok(rest, " ");
            const char *link_s = strtok(NULL, " ");
            const char *ts_s = strtok(NULL, " ");
            const char *frame_s = strtok(NULL, " \n");
            const long n = frame_s == NULL ? -1 : hex_decode(frame_s, frame, sizeof frame);
            if (!key_arg(key_s, key) || n < 0) {
                printf("error\n");
                continue;
            }
            wmr_sig_key_t k;
            wmr_sig_key_init(&k, key);
            wmr_sig_tag(&k, frame, (size_t)n, (uint8_t)strtoul(link_s, NULL, 10),
                        strtoull(ts_s, NULL, 10), tag);
            hex_print(tag, sizeof tag);
        } else if (strcmp(cmd, "K") == 0 && rest != NULL) {
            uint8_t key[WMR_SIG_KEY_SIZE];
            const char *key_s = strtok(rest, " ");
            const char *epoch_s = strtok(NULL, " \n");
            if (!key_arg(key_s, key) || epoch_s == NULL) {
                printf("error\n");
                continue;
            }
            wmr_sig_verifier_init(&verifier, key, (uint16_t)strtoul(epoch_s, NULL, 10));
            have_verifier = true;
            printf("ok\n");
        } else if (strcmp(cmd, "V") == 0 && rest != NULL && have_verifier) {
            uint8_t trailer[WMR_SIG_TRAILER_SIZE];
            const char *frame_s = strtok(rest, " ");
            const char *trailer_s = strtok(NULL, " \n");
            const long n = hex_decode(frame_s, frame, sizeof frame);
            if (n < 0 || trailer_s == NULL ||
                hex_decode(trailer_s, trailer, sizeof trailer) != (long)sizeof trailer) {
                printf("error\n");
                continue;
            }
            printf("%d\n", (int)wmr_sig_verify(&verifier, frame, (size_t)n, trailer));
        } else if (strcmp(cmd, "S") == 0 && have_verifier) {
            const wmr_sig_stats_t *st = &verifier.stats;
            printf("accepted=%" PRIu32 " bad_tag=%" PRIu32 " old_epoch=%" PRIu32
                   " replayed=%" PRIu32 " no_link_slot=%" PRIu32 "\n",
                   st->accepted, st->bad_tag, st->old_epoch, st->replayed, st->no_link_slot);
        } else {
            printf("error\n");
        }
    }
    return 0;
}
