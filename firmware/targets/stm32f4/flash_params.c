/* Persistent parameters in flash sector BOARD_PARAM_SECTOR, as one record (core/param_record.h):
 * header then data, programmed a word at a time after erasing the sector. Reading is a plain
 * memory read of the record. RM0090 section 3: unlock with KEY1/KEY2, wait for BSY to clear,
 * clear stale error flags, erase (SER + SNB + STRT), program (PG, 32-bit writes), lock; the data
 * cache is off meanwhile and reset after, so stale lines of the old record are never read.
 *
 * QEMU does not emulate the flash interface (hal_param_capacity() is 0 there), but its trace
 * shows every register access: tests/robot/test_registers.py runs this driver under QEMU (a test
 * build with WMR_FLASH_PARAMS_ON_EMULATOR=1) and checks the sequence up to the first programmed
 * word, which QEMU's read-only flash does not take, and the lock and cache reset after the
 * failure. The record format is unit-tested natively. The CPU stalls on instruction fetch while
 * the flash is busy; interrupts wait. */
#include <string.h>

#include "board.h"
#include "core/param_record.h"
#include "regs.h"
#include "target.h"

/* Busy waits: a 64 KB erase takes at most ~1.1 s; the loop stalls with the flash anyway, so this
 * bound (several seconds at 168 MHz) only catches a flash that never finishes. */
#define FLASH_BUSY_SPINS 100000000u

static bool flash_wait_not_busy(void)
{
    for (uint32_t i = 0u; i < FLASH_BUSY_SPINS; i++) {
        if ((FLASH_SR & FLASH_SR_BSY) == 0u) {
            return true;
        }
    }
    return false;
}

/* Wait for the operation to end; true when it ended without an error flag. */
static bool flash_wait_idle(void)
{
    return flash_wait_not_busy() && (FLASH_SR & FLASH_SR_ERRORS) == 0u;
}

static void flash_lock(void)
{
    FLASH_CR = FLASH_CR_LOCK;
}

static bool flash_unlock(void)
{
    if ((FLASH_CR & FLASH_CR_LOCK) != 0u) {
        FLASH_KEYR = FLASH_KEY1;
        FLASH_KEYR = FLASH_KEY2;
    }
    return (FLASH_CR & FLASH_CR_LOCK) == 0u;
}

static bool flash_program_word(uint32_t address, uint32_t word)
{
    FLASH_CR = FLASH_CR_PSIZE_X32 | FLASH_CR_PG;
    REG32(address) = word;
    const bool ok = flash_wait_idle();
    FLASH_CR = FLASH_CR_PSIZE_X32;
    return ok && REG32(address) == word;
}

/* Program bytes from address on, a word at a time (a short last word padded with 0xFF). */
static bool flash_program_bytes(uint32_t address, const uint8_t *bytes, size_t len)
{
    for (size_t i = 0u; i < len; i += 4u) {
        uint32_t word = 0xFFFFFFFFu;
        for (size_t b = 0u; b < 4u && i + b < len; b++) {
            word &= ~(0xFFu << (8u * b));
            word |= (uint32_t)bytes[i + b] << (8u * b);
        }
        if (!flash_program_word(address + (uint32_t)i, word)) {
            return false;
        }
    }
    return true;
}

/* The data cache may hold lines of the old record: keep it off while the sector changes (reads
 * then come from the flash itself), and reset it before turning it back on. */
static uint32_t data_cache_off(void)
{
    const uint32_t acr = FLASH_ACR;
    FLASH_ACR = acr & ~FLASH_ACR_DCEN;
    return acr;
}

static void data_cache_restore(uint32_t acr)
{
    FLASH_ACR = (acr & ~FLASH_ACR_DCEN) | FLASH_ACR_DCRST;
    FLASH_ACR = acr & ~FLASH_ACR_DCRST;
}

bool flash_params_read(uint8_t *buf, size_t len)
{
    const uint8_t *record = (const uint8_t *)(uintptr_t)BOARD_PARAM_BASE;
    if (len > BOARD_PARAM_CAPACITY || buf == NULL ||
        !wmr_param_record_valid(record, WMR_PARAM_RECORD_HEADER_SIZE + BOARD_PARAM_CAPACITY,
                                len)) {
        return false;
    }
    memcpy(buf, record + WMR_PARAM_RECORD_HEADER_SIZE, len);
    return true;
}

static const uint8_t *stored_record(void)
{
    return (const uint8_t *)(uintptr_t)BOARD_PARAM_BASE;
}

bool flash_params_write(const uint8_t *buf, size_t len)
{
    if (len > BOARD_PARAM_CAPACITY) {
        return false;
    }
    uint8_t header[WMR_PARAM_RECORD_HEADER_SIZE];
    wmr_param_record_header(header, buf, len);
    if (!flash_unlock()) {
        return false;
    }
    const uint32_t acr = data_cache_off();
    bool ok = flash_wait_not_busy();
    FLASH_SR = FLASH_SR_ERRORS; /* write 1 to clear stale error flags */
    if (ok) {
        /* whole-register writes (no read-modify-write): SER and SNB first, then STRT */
        const uint32_t erase = FLASH_CR_PSIZE_X32 | FLASH_CR_SER | (BOARD_PARAM_SECTOR << FLASH_CR_SNB_SHIFT);
        FLASH_CR = erase;
        FLASH_CR = erase | FLASH_CR_STRT;
        ok = flash_wait_idle();
        FLASH_CR = FLASH_CR_PSIZE_X32;
    }
    /* data first, header last: a write cut short leaves no valid header */
    ok = ok && flash_program_bytes(BOARD_PARAM_BASE + WMR_PARAM_RECORD_HEADER_SIZE, buf, len);
    ok = ok && flash_program_bytes(BOARD_PARAM_BASE, header, sizeof header);
    flash_lock();
    ok = ok && wmr_param_record_valid(stored_record(),
                                      WMR_PARAM_RECORD_HEADER_SIZE + BOARD_PARAM_CAPACITY, len);
    data_cache_restore(acr);
    return ok;
}
