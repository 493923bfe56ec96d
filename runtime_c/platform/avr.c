/* avr.c: firmware for an ATmega328P/2560 at 16 MHz: one program on board, servos, sensors, the serial link.
 *
 * Built with the program's generated C and its bl_serial_layout.h (tools/gen_serial_layout.py);
 * see docs/serial-protocol.md, "Firmware". The program ticks in one of two ways:
 * - on its own: Timer1 at the program's rate, sensors read through the HAL below;
 * - hardware in the loop: each SENSORS frame that arrives is one tick on those readings (a
 *   recorded sequence, or a simulator). While frames keep coming (any good frame in the last
 *   LISTEN_TICKS ticks) the firmware does not tick on its own, and it starts out listening.
 * After every tick it drives the servos and sends an ACTUATORS frame (telemetry; ack = the
 * sensor frame's seq, or its own tick count). A HELLO is answered with this build's hello.
 * GPIOR0 is 1 while the program ticks, so a simulator can count a tick's cycles exactly.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "bl_serial_layout.h"

#ifndef F_CPU
#define F_CPU 16000000UL
#endif
#ifndef BL_FW_BAUD
#define BL_FW_BAUD 500000UL   /* exact at 16 MHz with U2X; 115200 is 2% off */
#endif
/* a tick of silence after the last good frame, before the firmware ticks on its own: 0.5 s */
#define LISTEN_TICKS (BL_PROG_TICK_HZ / 2u + 1u)
/* Timer1 counts at F_CPU / 8: 2 counts a microsecond */
#define TICK_COUNTS (F_CPU / 8UL / BL_PROG_TICK_HZ)
#if TICK_COUNTS > 65535UL || TICK_COUNTS < 400UL
#error "the firmware's Timer1 ticks from 31 Hz to 5 kHz at 16 MHz"
#endif

#define ENC_MAX BL_SER_ENCODED_MAX(BL_PROG_MAX_FRAME)
#define RX_RING 64u    /* a power of two */

/* ---- the hardware abstraction: 12 servos, the ADC, the UART ------------------------------- */

/* Servo channel k: alpha[k] for k < 6, beta[k - 6] after. Pulses of 500..2500 us, one
 * channel after another (the hobby-servo frame of about 20 ms); 0 (0.1 degree) is 1500 us
 * and 1 us is 0.18 degree. Pins: channels 0..5 on PD2..PD7, 6..11 on PB0..PB5. */
#define NSERVO 12u
static volatile uint16_t servo_counts[NSERVO];
static volatile uint8_t servo_ch;

static void servo_pin(uint8_t ch, uint8_t on)
{
    if (ch < 6u) {
        if (on) PORTD |= (uint8_t)(1u << (ch + 2u));
        else PORTD &= (uint8_t)~(1u << (ch + 2u));
    } else {
        if (on) PORTB |= (uint8_t)(1u << (ch - 6u));
        else PORTB &= (uint8_t)~(1u << (ch - 6u));
    }
}

static uint16_t servo_us_counts(int16_t tenth_deg)
{
    int32_t us = 1500 + ((int32_t)tenth_deg * 5) / 9;
    if (us < 500) us = 500;
    if (us > 2500) us = 2500;
    return (uint16_t)(us * 2);
}

void bl_hal_servos(const BL_PROG_ACTUATORS *a);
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

ISR(TIMER1_COMPB_vect)
{
    servo_pin(servo_ch, 0);
    servo_ch = (uint8_t)(servo_ch + 1u == NSERVO ? 0u : servo_ch + 1u);
    servo_pin(servo_ch, 1);
    OCR1B += servo_counts[servo_ch];
}

uint16_t bl_hal_adc(uint8_t ch);
uint16_t bl_hal_adc(uint8_t ch)
{
    ADMUX = (uint8_t)((1u << REFS0) | (ch & 0x07u));
    ADCSRA |= (uint8_t)(1u << ADSC);
    while (ADCSRA & (1u << ADSC)) {
    }
    return ADC;
}

/* The board's sensors: force_beta on ADC0..5 (a current sense amplifier centred at 512),
 * whiskers on ADC6/7 (pulled up, closed reads low). The rest of Genghis's 22 analog inputs
 * need an external multiplexer; this board leaves them at 0, and a recorded or simulated
 * sequence can supply all of them over the serial line. */
void bl_hal_sensors(BL_PROG_SENSORS *s);
void bl_hal_sensors(BL_PROG_SENSORS *s)
{
    uint8_t k;
    (void)k;
#ifdef BL_PROG_HAS_SENSOR_force_beta
    for (k = 0; k < 6u; k++) s->force_beta.v[k] = (int16_t)(((int16_t)bl_hal_adc(k) - 512) * 2);
#endif
#ifdef BL_PROG_HAS_SENSOR_whisker
    for (k = 0; k < 2u; k++) s->whisker.v[k] = bl_hal_adc((uint8_t)(6u + k)) < 512u ? 1u : 0u;
#endif
    (void)s;
}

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

static void uart_put(uint8_t b)
{
    while (!(UCSR0A & (1u << UDRE0))) {
    }
    UDR0 = b;
}

static void hw_init(void)
{
    /* UART: 8N1, double speed */
    UBRR0 = (uint16_t)((F_CPU + 4UL * BL_FW_BAUD) / (8UL * BL_FW_BAUD) - 1UL);
    UCSR0A = (uint8_t)(1u << U2X0);
    UCSR0B = (uint8_t)((1u << RXEN0) | (1u << TXEN0) | (1u << RXCIE0));
    UCSR0C = (uint8_t)((1u << UCSZ01) | (1u << UCSZ00));
    /* servo pins out */
    DDRD |= 0xFCu;
    DDRB |= 0x3Fu;
    /* ADC on, clock / 128 */
    ADCSRA = (uint8_t)((1u << ADEN) | (1u << ADPS2) | (1u << ADPS1) | (1u << ADPS0));
    /* Timer1 free-running at F_CPU / 8; A: the tick, B: the servo chain */
    TCCR1A = 0;
    TCCR1B = (uint8_t)(1u << CS11);
    OCR1A = (uint16_t)TICK_COUNTS;
    OCR1B = 3000u;
    TIMSK1 = (uint8_t)((1u << OCIE1A) | (1u << OCIE1B));
}

/* ---- the firmware ------------------------------------------------------------------------- */

static BL_PROG_STATE st;
static BL_PROG_SENSORS sens;
static BL_PROG_ACTUATORS act;
static bl_ser_rx rx;
static bl_ser_counters cnt;
static uint8_t rxbuf[ENC_MAX];
static uint8_t scratch[BL_PROG_MAX_FRAME];
static uint8_t enc[ENC_MAX];
static uint16_t tx_seq, own_ticks, sens_last;
static uint8_t sens_have;
static uint16_t quiet = 0;    /* ticks since the last good frame; starts listening */

static void send(uint8_t type, const uint8_t *payload, uint16_t n)
{
    size_t m = bl_ser_encode(type, tx_seq++, payload, n, scratch, enc), i;
    for (i = 0; i < m; i++) uart_put(enc[i]);
}

static void tick(uint16_t ack)
{
    static uint8_t p[BL_PROG_ACT_PAYLOAD];
    GPIOR0 = 1;
    BL_PROG_TICK(&st, &sens, &act);
    GPIOR0 = 0;
    bl_hal_servos(&act);
    p[0] = (uint8_t)(ack & 0xFFu);
    p[1] = (uint8_t)(ack >> 8);
    p[2] = 0;
    bl_ser_pack(&bl_prog_actuators_layout, &act, p + BL_SER_ACT_PREFIX);
    send(BL_SER_ACTUATORS, p, (uint16_t)sizeof p);
}

static void on_frame(const bl_ser_frame *f)
{
    quiet = 0;
    if (f->type == BL_SER_HELLO) {
        static uint8_t p[BL_SER_HELLO_SIZE];
        if (bl_ser_hello_check(f->payload, f->len, (uint16_t)BL_PROG_TICK_HZ, (uint16_t)BL_PROG_SENSORS_WIRE,
                               (uint16_t)BL_PROG_ACTUATORS_WIRE, bl_prog_layout_hash) != 0)
            cnt.hello++;
        sens_have = 0;     /* a new session numbers its frames from anew */
        bl_ser_hello_pack(p, BL_SER_ROLE_ROBOT, (uint16_t)BL_PROG_TICK_HZ, (uint16_t)BL_PROG_SENSORS_WIRE,
                          (uint16_t)BL_PROG_ACTUATORS_WIRE, bl_prog_layout_hash);
        send(BL_SER_HELLO, p, (uint16_t)sizeof p);
    } else if (f->type == BL_SER_SENSORS) {
        if (f->len != BL_PROG_SENSORS_WIRE) {
            cnt.length++;
        } else if (bl_ser_unpack(&bl_prog_sensors_layout, f->payload, &sens) != 0) {
            cnt.value++;
        } else if (bl_ser_seq_accept(&sens_last, &sens_have, f->seq, &cnt)) {
            tick(f->seq);
        }
    } else {
        cnt.type++;
    }
}

int main(void)
{
    bl_ser_frame f;
    hw_init();
    bl_ser_rx_init(&rx, rxbuf, (uint16_t)sizeof rxbuf);
    BL_PROG_INIT(&st);
    BL_PROG_SAFE(&act);
    bl_hal_servos(&act);
    sei();
    for (;;) {
        while (rx_tail != rx_head) {
            uint8_t b = rx_ring[rx_tail];
            rx_tail = (uint8_t)((rx_tail + 1u) & (RX_RING - 1u));
            if (bl_ser_rx_byte(&rx, b, &f, &cnt)) on_frame(&f);
        }
        if (tick_due) {
            tick_due = 0;
            if (quiet < LISTEN_TICKS) {
                quiet++;
            } else {
                bl_hal_sensors(&sens);
                tick(own_ticks++);
            }
        }
        cli();
        if (rx_tail == rx_head && !tick_due) {
            sleep_enable();
            sei();
            sleep_cpu();
            sleep_disable();
        }
        sei();
    }
}
