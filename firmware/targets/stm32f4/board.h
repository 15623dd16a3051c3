/* The board: an STM32F405 with a TB6612FNG dual motor driver, two quadrature-encoder gear
 * motors, a Bluetooth serial module on USART1 and the HIL/debug port on USART2.
 * The one place that says which pin does what (docs/firmware.md repeats it as a table). */
#ifndef STM32F4_BOARD_H
#define STM32F4_BOARD_H

#include "regs.h"

/* Crystal (HSE). If it does not start, the clock setup falls back to the internal 16 MHz HSI. */
#ifndef BOARD_HSE_HZ
#define BOARD_HSE_HZ 8000000u
#endif
#define BOARD_HSI_HZ 16000000u
/* QEMU's netduinoplus2 clocks the core (and so SysTick) at a fixed 168 MHz whatever the RCC
 * says; its RCC is not emulated and reads as 0. */
#define BOARD_EMULATOR_SYSCLK_HZ 168000000u

#define BOARD_LINK_BAUD 115200u /* USART1: host link (HC-05 class Bluetooth module) */
#define BOARD_HIL_BAUD 115200u  /* USART2: HIL port to the plant emulator, or debug */

/* USART1 link: PA9 TX, PA10 RX, alternate function 7 */
#define BOARD_LINK_GPIO GPIOA_BASE
#define BOARD_LINK_TX_PIN 9u
#define BOARD_LINK_RX_PIN 10u
#define BOARD_LINK_AF 7u

/* USART2 HIL: PA2 TX, PA3 RX, AF7 */
#define BOARD_HIL_GPIO GPIOA_BASE
#define BOARD_HIL_TX_PIN 2u
#define BOARD_HIL_RX_PIN 3u
#define BOARD_HIL_AF 7u

/* TB6612 PWM: TIM3 CH3 on PB0 -> PWMA (left motor), TIM3 CH4 on PB1 -> PWMB (right), AF2 */
#define BOARD_PWM_TIMER TIM3_BASE
#define BOARD_PWM_GPIO GPIOB_BASE
#define BOARD_PWM_LEFT_PIN 0u
#define BOARD_PWM_RIGHT_PIN 1u
#define BOARD_PWM_LEFT_CHANNEL 3u
#define BOARD_PWM_RIGHT_CHANNEL 4u
#define BOARD_PWM_AF 2u
#define BOARD_PWM_HZ 20000u

/* TB6612 direction and standby: AIN1 PB12, AIN2 PB13, BIN1 PB14, BIN2 PB15, STBY PB8 */
#define BOARD_DIR_GPIO GPIOB_BASE
#define BOARD_AIN1_PIN 12u
#define BOARD_AIN2_PIN 13u
#define BOARD_BIN1_PIN 14u
#define BOARD_BIN2_PIN 15u
#define BOARD_STBY_PIN 8u

/* Encoders on the two 32-bit timers, encoder mode 3 (x4 quadrature):
 * left  TIM2 CH1 PA15, CH2 PB3 (AF1);  right TIM5 CH1 PA0, CH2 PA1 (AF2) */
#define BOARD_ENC_LEFT_TIMER TIM2_BASE
#define BOARD_ENC_LEFT_A_GPIO GPIOA_BASE
#define BOARD_ENC_LEFT_A_PIN 15u
#define BOARD_ENC_LEFT_B_GPIO GPIOB_BASE
#define BOARD_ENC_LEFT_B_PIN 3u
#define BOARD_ENC_LEFT_AF 1u
#define BOARD_ENC_RIGHT_TIMER TIM5_BASE
#define BOARD_ENC_RIGHT_GPIO GPIOA_BASE
#define BOARD_ENC_RIGHT_A_PIN 0u
#define BOARD_ENC_RIGHT_B_PIN 1u
#define BOARD_ENC_RIGHT_AF 2u

/* The motors face opposite ways: the right one turns the other way for forward motion.
 * 1 flips that side's direction pins and encoder sign so "forward" is positive on both. */
#define BOARD_LEFT_REVERSED 0
#define BOARD_RIGHT_REVERSED 1

/* Persistent parameters: flash sector 4 (64 KB at 0x08010000), just past the 64 KB the image
 * may use (the linker script holds the image to sectors 0-3). Erasing it takes ~0.55 s typical,
 * 1.1 s at most (RM0090 / datasheet, x32): the watchdog is stretched meanwhile. */
#define BOARD_PARAM_SECTOR 4u
#define BOARD_PARAM_BASE 0x08010000u
#define BOARD_PARAM_CAPACITY 1024u

/* Ring buffer sizes (powers of two), bytes. Link RX holds more than one 100 ms tick of
 * 115200 baud (~1150 bytes), so a slow tick never loses streamed input. */
#define BOARD_LINK_RX_SIZE 2048u
#define BOARD_LINK_TX_SIZE 1024u
#define BOARD_HIL_RX_SIZE 256u
#define BOARD_HIL_TX_SIZE 256u

#endif
