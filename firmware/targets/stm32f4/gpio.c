/* GPIO (RM0090 section 8): every pin the board uses is set up at once, port by port, from the
 * generated board.h (tools/boardgen.py works the fields out from boards/<name>.toml). Each
 * register is read, the board's fields replaced and written back once, so pins the board does
 * not name (SWD on PA13/PA14 among them) keep their reset configuration. */
#include "board.h"
#include "regs.h"
#include "target.h"

typedef struct {
    uint32_t base;
    uint32_t moder_mask;
    uint32_t moder;
    uint32_t otyper_mask;
    uint32_t otyper;
    uint32_t ospeedr; /* same mask as MODER */
    uint32_t pupdr;   /* same mask as MODER */
    uint32_t afr_mask[2];
    uint32_t afr[2];
} gpio_port_config_t;

static const gpio_port_config_t board_ports[BOARD_GPIO_PORT_COUNT] = BOARD_GPIO_PORTS;

static void replace_fields(volatile uint32_t *reg, uint32_t mask, uint32_t value)
{
    *reg = (*reg & ~mask) | value;
}

void gpio_init_board(void)
{
    for (unsigned i = 0u; i < BOARD_GPIO_PORT_COUNT; i++) {
        const gpio_port_config_t *p = &board_ports[i];
        /* function, pull and speed first, the mode last: a pin becomes an output or an
         * alternate function only once the rest is right (the output level was preset) */
        replace_fields(&GPIO_AFR(p->base, 0u), p->afr_mask[0], p->afr[0]);
        replace_fields(&GPIO_AFR(p->base, 1u), p->afr_mask[1], p->afr[1]);
        replace_fields(&GPIO_OTYPER(p->base), p->otyper_mask, p->otyper);
        replace_fields(&GPIO_OSPEEDR(p->base), p->moder_mask, p->ospeedr);
        replace_fields(&GPIO_PUPDR(p->base), p->moder_mask, p->pupdr);
        replace_fields(&GPIO_MODER(p->base), p->moder_mask, p->moder);
    }
}

void gpio_write(uint32_t port_base, unsigned pin, bool high)
{
    GPIO_BSRR(port_base) = high ? (1u << pin) : (1u << (pin + 16u));
}
