/* Vector table and reset: copy .data, zero .bss, enable the FPU, then main. */
#include <stdint.h>

#include "regs.h"
#include "target.h"

/* From the linker script: addresses only (arrays of unknown size, so indexing them is fine) */
extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _estack[];

typedef void (*vector_t)(void);

/* The table ends at the highest interrupt the firmware enables (USART2, IRQ 38; the NVIC is
 * enabled for USART1 and USART2 only, usart.c): an interrupt that is never enabled never fetches a
 * vector, so the other 43 of the part's 82 (172 bytes of flash) are left out (issue 14). */
#define VECTOR_IRQS (IRQ_USART2 + 1u)
#if IRQ_USART1 >= IRQ_USART2 || IRQ_USART2 >= IRQ_COUNT
#error "the vector table must reach the USART interrupts"
#endif

typedef struct {
    const void *initial_stack;
    vector_t handlers[15 + VECTOR_IRQS];
} vector_table_t;

#define D Default_Handler

__attribute__((section(".isr_vector"), used)) static const vector_table_t vector_table = {
    _estack,
    {
        /* Cortex-M4 exceptions 1..15 */
        Reset_Handler, D /* NMI */, D /* HardFault */, D /* MemManage */, D /* BusFault */,
        D /* UsageFault */, 0, 0, 0, 0, D /* SVCall */, D /* DebugMon */, 0, D /* PendSV */,
        SysTick_Handler,
        /* IRQ 0..36 */
        D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D,
        D, D, D, D, D, D, D,
        /* IRQ 37 USART1, 38 USART2 */
        USART1_IRQHandler, USART2_IRQHandler,
    },
};

void Default_Handler(void)
{
    /* An unexpected interrupt or a fault: stop here; the watchdog (when started) resets. */
    for (;;) {
    }
}

/* Words between two linker symbols, computed on addresses (comparing pointers to different
 * objects is undefined in C). */
static uint32_t words_between(const uint32_t *start, const uint32_t *end)
{
    return (uint32_t)(((uintptr_t)end - (uintptr_t)start) / sizeof(uint32_t));
}

void Reset_Handler(void)
{
    const uint32_t data_words = words_between(_sdata, _edata);
    const uint32_t *src = _sidata;
    uint32_t *data = _sdata;
    for (uint32_t i = 0u; i < data_words; i++) {
        data[i] = src[i];
    }
    const uint32_t bss_words = words_between(_sbss, _ebss);
    uint32_t *bss = _sbss;
    for (uint32_t i = 0u; i < bss_words; i++) {
        bss[i] = 0u;
    }
    SCB_VTOR = (uint32_t)(uintptr_t)&vector_table;
    /* Full access to CP10 and CP11 (the FPU) before any float instruction runs. */
    SCB_CPACR |= (0xFu << 20);
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    (void)main();
    for (;;) {
    }
}
