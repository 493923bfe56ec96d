/* avr_hal.h: the AVR firmware's hardware abstraction (avr_hal.c), shared by the two firmwares:
 * avr.c (the program on board) and avr_relay.c (the robot's side of a PC in the loop).
 *
 * 12 servos (hobby-servo pulses from Timer1 compare B), the ADC and the program's sensors on it,
 * UART0 with an interrupt-fed receive ring, and the tick: Timer1 compare A at BL_PROG_TICK_HZ.
 * Which pins are used is the board header's (boards/BOARD.h, chosen with -DBL_BOARD_H="...").
 */
#ifndef BL_AVR_HAL_H
#define BL_AVR_HAL_H

#include "bl_serial_layout.h"

/* UART 8N1 at BL_FW_BAUD, servo pins out (all at 1500 us), ADC on, Timer1 running. Call sei() after. */
void bl_hal_init(void);
/* Servo channel k: alpha[k] for k < 6, beta[k - 6] after; 1500 us + 0.556 us per 0.1 degree, 500..2500 us. */
void bl_hal_servos(const BL_PROG_ACTUATORS *a);
/* One 10-bit conversion of ADC channel ch (0..7, or 0..15 on a part with MUX5), AVcc reference. */
uint16_t bl_hal_adc(uint8_t ch);
/* The board's sensors (force_beta, whisker) into s; the program's other sensors are left as they are. */
void bl_hal_sensors(BL_PROG_SENSORS *s);
/* 1 and the next byte received, or 0 when none is waiting. */
uint8_t bl_hal_rx(uint8_t *b);
/* Sends n bytes (waits for the UART). */
void bl_hal_tx(const uint8_t *p, size_t n);
/* 1 when a tick came since the last call (a late caller loses the ticks in between). */
uint8_t bl_hal_tick_due(void);
/* Sleeps until the next interrupt, unless a byte or a tick is already waiting. */
void bl_hal_idle(void);

#endif
