/* Vector table and reset: copy .data, zero .bss, enable the FPU, then main. */
#include <stdint.h>

#include "regs.h"
#include "target.h"

/* From the linker script */
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;

typedef void (*vector_t)(void);

typedef struct {
    const void *initial_stack;
    vector_t handlers[15 + IRQ_COUNT];
} vector_table_t;

#define D Default_Handler

__attribute__((section(".isr_vector"), used)) static const vector_table_t vector_table = {
    &_estack,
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
        /* IRQ 39..81 */
        D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D,
        D, D, D, D, D, D, D, D, D, D, D, D, D,
    },
};

void Default_Handler(void)
{
    /* An unexpected interrupt or a fault: stop here; the watchdog (when started) resets. */
    for (;;) {
    }
}

void Reset_Handler(void)
{
    const uint32_t *src = &_sidata;
    for (uint32_t *dst = &_sdata; dst < &_edata;) {
        *dst++ = *src++;
    }
    for (uint32_t *dst = &_sbss; dst < &_ebss;) {
        *dst++ = 0u;
    }
    SCB_VTOR = (uint32_t)(uintptr_t)&vector_table;
    /* Full access to CP10 and CP11 (the FPU) before any float instruction runs. */
    SCB_CPACR |= (0xFu << 20);
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    (void)main();
    for (;;) {
    }
}
