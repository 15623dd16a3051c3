/* USART1 (link) and USART2 (HIL) with interrupt-driven receive and transmit ring buffers.
 *
 * Receive: the RXNE interrupt moves each byte into the RX ring (a full ring drops the byte and
 * counts it). Transmit: usart_write queues bytes in the TX ring, then, with interrupts masked
 * for a few cycles, feeds the data register while it is empty and enables the TXE interrupt
 * for the rest. The ISR never waits. This also works on QEMU 7.2, whose USART sends at once,
 * keeps TXE set, and raises no TXE interrupt: there the direct feed sends everything. */
#include "core/ring.h"
#include "regs.h"
#include "target.h"

typedef struct {
    uint32_t base;
    wmr_ring_t rx;
    wmr_ring_t tx;
    volatile uint32_t rx_dropped;
} usart_port_t;

/* Ring sizes (powers of two), bytes; docs/firmware.md ("RAM") has the reasoning. The main loop
 * empties link RX every pass, and its longest pass without a flash write is a control tick plus
 * the frames of one poll (under 0.2 ms at 168 MHz; 115200 baud brings 11.5 bytes a ms), so 512
 * bytes hold 44 ms of input: more than two of the largest frames (REF_POSES, 252 bytes on the
 * wire) and 200 times the longest pass. (A flash write stalls the CPU, interrupts included: no
 * ring size helps there, and it only happens at rest.) Link TX holds a TELEMETRY and HEARTBEAT
 * (about 110 bytes a step) four times over; the PARAM_GET 255 dump only queues while a whole
 * largest frame fits. */
#define LINK_RX_SIZE 512u
#define LINK_TX_SIZE 512u
#define HIL_RX_SIZE 256u
#define HIL_TX_SIZE 256u

static volatile uint8_t link_rx_storage[LINK_RX_SIZE];
static volatile uint8_t link_tx_storage[LINK_TX_SIZE];
static volatile uint8_t hil_rx_storage[HIL_RX_SIZE];
static volatile uint8_t hil_tx_storage[HIL_TX_SIZE];

static usart_port_t ports[2];

void usart_init(unsigned port, uint32_t pclk_hz, uint32_t baud)
{
    usart_port_t *p = &ports[port & 1u];
    if (port == 0u) {
        p->base = USART1_BASE;
        (void)wmr_ring_init(&p->rx, link_rx_storage, sizeof link_rx_storage);
        (void)wmr_ring_init(&p->tx, link_tx_storage, sizeof link_tx_storage);
        RCC_APB2ENR |= RCC_APB2ENR_USART1; /* its pins: gpio_init_board */
    } else {
        p->base = USART2_BASE;
        (void)wmr_ring_init(&p->rx, hil_rx_storage, sizeof hil_rx_storage);
        (void)wmr_ring_init(&p->tx, hil_tx_storage, sizeof hil_tx_storage);
        RCC_APB1ENR |= RCC_APB1ENR_USART2;
    }
    p->rx_dropped = 0u;
    const uint32_t base = p->base;
    USART_CR1(base) = 0u;
    USART_CR2(base) = 0u; /* 1 stop bit */
    USART_CR3(base) = 0u; /* no flow control */
    USART_BRR(base) = (pclk_hz + baud / 2u) / baud; /* 16x oversampling: BRR = f / baud */
    USART_CR1(base) = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    const uint32_t irq = port == 0u ? IRQ_USART1 : IRQ_USART2;
    NVIC_IPR_BYTE(irq) = 0x40u; /* below nothing in particular; SysTick stays at 0 */
    NVIC_ISER(irq >> 5) = 1u << (irq & 31u);
}

static void usart_irq(usart_port_t *p)
{
    const uint32_t base = p->base;
    const uint32_t sr = USART_SR(base);
    if ((sr & (USART_SR_RXNE | USART_SR_ORE)) != 0u) {
        const uint8_t byte = (uint8_t)USART_DR(base); /* reading DR also clears ORE */
        if ((sr & USART_SR_ORE) != 0u) {
            p->rx_dropped++; /* the byte after this one was lost in the hardware */
        }
        if (!wmr_ring_put(&p->rx, byte)) {
            p->rx_dropped++;
        }
    }
    if ((USART_CR1(base) & USART_CR1_TXEIE) != 0u && (sr & USART_SR_TXE) != 0u) {
        uint8_t byte;
        if (wmr_ring_get(&p->tx, &byte)) {
            USART_DR(base) = byte;
        } else {
            USART_CR1(base) &= ~USART_CR1_TXEIE;
        }
    }
}

void USART1_IRQHandler(void)
{
    usart_irq(&ports[0]);
}

void USART2_IRQHandler(void)
{
    usart_irq(&ports[1]);
}

size_t usart_read(unsigned port, uint8_t *buf, size_t max_len)
{
    return wmr_ring_read(&ports[port & 1u].rx, buf, max_len);
}

size_t usart_write(unsigned port, const uint8_t *buf, size_t len)
{
    usart_port_t *p = &ports[port & 1u];
    const size_t queued = wmr_ring_write(&p->tx, buf, len);
    const uint32_t primask = irq_save();
    uint8_t byte;
    while ((USART_SR(p->base) & USART_SR_TXE) != 0u && wmr_ring_get(&p->tx, &byte)) {
        USART_DR(p->base) = byte;
    }
    if (wmr_ring_used(&p->tx) > 0u) {
        USART_CR1(p->base) |= USART_CR1_TXEIE;
    }
    irq_restore(primask);
    return queued;
}

size_t usart_write_space(unsigned port)
{
    return wmr_ring_free(&ports[port & 1u].tx);
}

size_t usart_rx_pending(unsigned port)
{
    return wmr_ring_used(&ports[port & 1u].rx);
}

uint32_t usart_rx_dropped(unsigned port)
{
    return ports[port & 1u].rx_dropped;
}
