/* GPIO configuration (RM0090 section 8). Read-modify-write of the 2- and 4-bit fields. */
#include "regs.h"
#include "target.h"

void gpio_set_mode(uint32_t port_base, unsigned pin, uint32_t mode)
{
    const uint32_t shift = 2u * pin;
    GPIO_MODER(port_base) = (GPIO_MODER(port_base) & ~(0x3u << shift)) | (mode << shift);
    GPIO_OSPEEDR(port_base) |= (0x2u << shift); /* fast: enough for 115200 baud and 20 kHz */
}

void gpio_set_af(uint32_t port_base, unsigned pin, unsigned af)
{
    const uint32_t shift = 4u * (pin & 7u);
    const unsigned reg = pin >> 3;
    GPIO_AFR(port_base, reg) = (GPIO_AFR(port_base, reg) & ~(0xFu << shift)) | ((uint32_t)af << shift);
    gpio_set_mode(port_base, pin, GPIO_MODE_AF);
}

void gpio_set_pull(uint32_t port_base, unsigned pin, uint32_t pull)
{
    const uint32_t shift = 2u * pin;
    GPIO_PUPDR(port_base) = (GPIO_PUPDR(port_base) & ~(0x3u << shift)) | (pull << shift);
}

void gpio_write(uint32_t port_base, unsigned pin, bool high)
{
    GPIO_BSRR(port_base) = high ? (1u << pin) : (1u << (pin + 16u));
}
