/* boards/default.h: the default board's pins (an ATmega328P or 2560 board, the Arduino Uno's pin names).
 *
 * Selected with BOARD=default (tools/build_target.py --board default, make firmware BOARD=default).
 * A board header says where the HAL's 12 servo channels and its analog inputs are
 * (docs/serial-protocol.md, "Boards"):
 *   BL_BOARD_SERVO_PORT(k), BL_BOARD_SERVO_DDR(k), BL_BOARD_SERVO_BIT(k): servo channel k
 *     (0..5: alpha[0..5], 6..11: beta[0..5]) is bit BIT of PORT, made an output through DDR;
 *   BL_BOARD_ADC_FORCE_BETA(k) (k 0..5), BL_BOARD_ADC_WHISKER(k) (k 0..1): ADC channels.
 * Each is an expression in k, evaluated where it is used.
 */
#ifndef BL_BOARD_H_INCLUDED
#define BL_BOARD_H_INCLUDED

#define BL_BOARD_NAME "default"

/* alpha 0..5 on PD2..PD7 (Uno D2..D7), beta 0..5 on PB0..PB5 (D8..D13) */
#define BL_BOARD_SERVO_PORT(k) ((k) < 6u ? &PORTD : &PORTB)
#define BL_BOARD_SERVO_DDR(k) ((k) < 6u ? &DDRD : &DDRB)
#define BL_BOARD_SERVO_BIT(k) ((k) < 6u ? (uint8_t)((k) + 2u) : (uint8_t)((k) - 6u))

/* force_beta 0..5 on ADC0..5 (A0..A5), whiskers on ADC6/7 */
#define BL_BOARD_ADC_FORCE_BETA(k) ((uint8_t)(k))
#define BL_BOARD_ADC_WHISKER(k) ((uint8_t)(6u + (k)))

#endif
