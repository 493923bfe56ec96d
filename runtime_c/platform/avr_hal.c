/* avr_hal.c: servos, ADC, sensors, UART and the tick timer of the AVR firmwares (avr_hal.h). */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "avr_hal.h"

#ifndef BL_BOARD_H
#define BL_BOARD_H "boards/default.h"
#endif
#include BL_BOARD_H

#ifndef F_CPU
#define F_CPU 16000000UL
#endif
#ifndef BL_FW_BAUD
#define BL_FW_BAUD 500000UL   /* exact at 16 MHz with U2X; 115200 is 2% off */
#endif
/* Timer1 counts at F_CPU / 8: 2 counts a microsecond */
#define TICK_COUNTS (F_CPU / 8UL / BL_PROG_TICK_HZ)
#if TICK_COUNTS > 65535UL || TICK_COUNTS < 400UL
#error "the firmware's Timer1 ticks from 31 Hz to 5 kHz at 16 MHz"
#endif
/* Received bytes wait here while the main loop sends a frame or reads the ADC (a hello answered
 * with the first readings keeps it 2..3 ms from the ring: 100..150 bytes at 500000 baud). */
#ifndef BL_FW_RX_RING
#define BL_FW_RX_RING 256u
#endif
#if BL_FW_RX_RING != 256u && BL_FW_RX_RING != 128u && BL_FW_RX_RING != 64u && BL_FW_RX_RING != 32u
#error "BL_FW_RX_RING is 32, 64, 128 or 256"
#endif
#define RX_RING BL_FW_RX_RING

/* ---- servos: pulses of 500..2500 us, one channel after another (the hobby-servo frame of about
 * 20 ms); 0 (0.1 degree) is 1500 us and 1 us is 0.18 degree -------------------------------------- */
#define NSERVO 12u
static volatile uint16_t servo_counts[NSERVO];
static uint8_t servo_ch;
static volatile uint8_t *servo_port, *next_port;    /* the pins of channel servo_ch and of the next */
static uint8_t servo_mask, next_mask;

static uint16_t servo_us_counts(int16_t tenth_deg)
{
    int32_t us = 1500 + ((int32_t)tenth_deg * 5) / 9;
    if (us < 500) us = 500;
    if (us > 2500) us = 2500;
    return (uint16_t)(us * 2);
}

void bl_hal_servos(const BL_PROG_ACTUATORS *a)
{
    uint16_t c[NSERVO];
    uint8_t k;
    for (k = 0; k < NSERVO; k++) c[k] = servo_us_counts(0);
#ifdef BL_PROG_HAS_ACTUATOR_alpha
    for (k = 0; k < 6u; k++) c[k] = servo_us_counts(a->alpha.v[k]);
#endif
#ifdef BL_PROG_HAS_ACTUATOR_beta
    for (k = 0; k < 6u; k++) c[6u + k] = servo_us_counts(a->beta.v[k]);
#endif
    (void)a;
    cli();
    for (k = 0; k < NSERVO; k++) servo_counts[k] = c[k];
    sei();
}

/* One channel's pulse ends where the next one's begins. The next pin is looked up one interrupt
 * ahead, so that both writes come first, a fixed few cycles after the compare match: a pulse is
 * as long as its counts whichever port its channel and the next are on. */
ISR(TIMER1_COMPB_vect)
{
    uint8_t after;
    *servo_port &= (uint8_t)~servo_mask;
    *next_port |= next_mask;
    servo_port = next_port;
    servo_mask = next_mask;
    servo_ch = (uint8_t)(servo_ch + 1u == NSERVO ? 0u : servo_ch + 1u);
    OCR1B += servo_counts[servo_ch];
    after = (uint8_t)(servo_ch + 1u == NSERVO ? 0u : servo_ch + 1u);
    next_port = BL_BOARD_SERVO_PORT(after);
    next_mask = (uint8_t)(1u << BL_BOARD_SERVO_BIT(after));
}

/* ---- ADC and sensors ---------------------------------------------------------------------- */

uint16_t bl_hal_adc(uint8_t ch)
{
    ADMUX = (uint8_t)((1u << REFS0) | (ch & 0x07u));
#ifdef MUX5
    if (ch & 0x08u) ADCSRB |= (uint8_t)(1u << MUX5);
    else ADCSRB &= (uint8_t)~(1u << MUX5);
#endif
    ADCSRA |= (uint8_t)(1u << ADSC);
    while (ADCSRA & (1u << ADSC)) {
    }
    return ADC;
}

/* force_beta: a current sense amplifier centred at 512, (adc - 512) * 2; whiskers pulled up, a
 * closed one reads low (< 512). The rest of Genghis's 22 analog inputs need an external
 * multiplexer; this HAL leaves them as they are (0 from the start), and a recorded or simulated
 * sequence can supply all of them over the serial line. */
void bl_hal_sensors(BL_PROG_SENSORS *s)
{
    uint8_t k;
    (void)k;
#ifdef BL_PROG_HAS_SENSOR_force_beta
    for (k = 0; k < 6u; k++)
        s->force_beta.v[k] = (int16_t)(((int16_t)bl_hal_adc(BL_BOARD_ADC_FORCE_BETA(k)) - 512) * 2);
#endif
#ifdef BL_PROG_HAS_SENSOR_whisker
    for (k = 0; k < 2u; k++) s->whisker.v[k] = bl_hal_adc(BL_BOARD_ADC_WHISKER(k)) < 512u ? 1u : 0u;
#endif
    (void)s;
}

/* ---- UART and the tick ------------------------------------------------------------------- */

static volatile uint8_t rx_ring[RX_RING];
static volatile uint8_t rx_head, rx_tail;
static volatile uint8_t tick_due;

#ifdef USART0_RX_vect
#define BL_UART_RX_VECT USART0_RX_vect
#else
#define BL_UART_RX_VECT USART_RX_vect
#endif

ISR(BL_UART_RX_VECT)
{
    uint8_t b = UDR0;
    uint8_t next = (uint8_t)((rx_head + 1u) & (RX_RING - 1u));
    if (next != rx_tail) {
        rx_ring[rx_head] = b;
        rx_head = next;
    }
}

ISR(TIMER1_COMPA_vect)
{
    OCR1A += (uint16_t)TICK_COUNTS;
    tick_due = 1;
}

uint8_t bl_hal_rx(uint8_t *b)
{
    if (rx_tail == rx_head) return 0;
    *b = rx_ring[rx_tail];
    rx_tail = (uint8_t)((rx_tail + 1u) & (RX_RING - 1u));
    return 1;
}

void bl_hal_tx(const uint8_t *p, size_t n)
{
    while (n--) {
        while (!(UCSR0A & (1u << UDRE0))) {
        }
        UDR0 = *p++;
    }
}

uint8_t bl_hal_tick_due(void)
{
    uint8_t t;
    cli();
    t = tick_due;
    tick_due = 0;
    sei();
    return t;
}

void bl_hal_idle(void)
{
    cli();
    if (rx_tail == rx_head && !tick_due) {
        sleep_enable();
        sei();
        sleep_cpu();
        sleep_disable();
    }
    sei();
}

void bl_hal_init(void)
{
    uint8_t k;
    /* UART: 8N1, double speed */
    UBRR0 = (uint16_t)((F_CPU + 4UL * BL_FW_BAUD) / (8UL * BL_FW_BAUD) - 1UL);
    UCSR0A = (uint8_t)(1u << U2X0);
    UCSR0B = (uint8_t)((1u << RXEN0) | (1u << TXEN0) | (1u << RXCIE0));
    UCSR0C = (uint8_t)((1u << UCSZ01) | (1u << UCSZ00));
    /* servo pins out, every channel at 1500 us until told otherwise */
    for (k = 0; k < NSERVO; k++) {
        volatile uint8_t *ddr = BL_BOARD_SERVO_DDR(k);
        *ddr |= (uint8_t)(1u << BL_BOARD_SERVO_BIT(k));
        servo_counts[k] = servo_us_counts(0);
    }
    servo_ch = NSERVO - 1u;    /* the chain starts with channel 0 */
    servo_port = BL_BOARD_SERVO_PORT(NSERVO - 1u);
    servo_mask = 0;
    next_port = BL_BOARD_SERVO_PORT(0u);
    next_mask = (uint8_t)(1u << BL_BOARD_SERVO_BIT(0u));
    /* ADC on, clock / 128 */
    ADCSRA = (uint8_t)((1u << ADEN) | (1u << ADPS2) | (1u << ADPS1) | (1u << ADPS0));
    /* Timer1 free-running at F_CPU / 8; A: the tick, B: the servo chain */
    TCCR1A = 0;
    TCCR1B = (uint8_t)(1u << CS11);
    OCR1A = (uint16_t)TICK_COUNTS;
    OCR1B = 3000u;
    TIMSK1 = (uint8_t)((1u << OCIE1A) | (1u << OCIE1B));
}
