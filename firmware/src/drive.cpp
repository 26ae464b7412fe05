#include "drive.h"

#include <Arduino.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

// ---- motors -----------------------------------------------------------------------------
static volatile uint8_t *const kOcr[MOTOR_COUNT] = {&OCR4AL, &OCR4BL, &OCR4CL, &OCR1AL,
                                                     &OCR5AL, &OCR5BL, &OCR5CL, &OCR1BL};

void motors_init() {
  DDRA = 0xFF;  // directions, pins 22..29
  PORTA = 0;
  for (uint8_t k = 0; k < MOTOR_COUNT; k++) *kOcr[k] = 0;
  // 8-bit phase-correct PWM (WGM = 1), prescaler 1: 31.4 kHz, above hearing, as the lab used.
  TCCR1A = _BV(COM1A1) | _BV(COM1B1) | _BV(WGM10);
  TCCR1B = _BV(CS10);
  TCCR4A = _BV(COM4A1) | _BV(COM4B1) | _BV(COM4C1) | _BV(WGM40);
  TCCR4B = _BV(CS40);
  TCCR5A = _BV(COM5A1) | _BV(COM5B1) | _BV(COM5C1) | _BV(WGM50);
  TCCR5B = _BV(CS50);
  DDRB |= _BV(PB5) | _BV(PB6);              // OC1A, OC1B
  DDRH |= _BV(PH3) | _BV(PH4) | _BV(PH5);   // OC4A..C
  DDRL |= _BV(PL3) | _BV(PL4) | _BV(PL5);   // OC5A..C
}

void motor_set(uint8_t k, int16_t pwm) {
  if (pwm > 255) pwm = 255;
  if (pwm < -255) pwm = -255;
  if (pwm >= 0)
    PORTA |= (uint8_t)(1u << k);
  else
    PORTA &= (uint8_t)~(1u << k);
  *kOcr[k] = (uint8_t)(pwm >= 0 ? pwm : -pwm);
}

// ---- encoders ---------------------------------------------------------------------------
static volatile int32_t g_enc[4];

// Channel A rising edge; channel B's level tells the direction (quadrature, x1 decoding).
ISR(INT0_vect) { g_enc[0] += (PINC & _BV(PC0)) ? 1 : -1; }
ISR(INT1_vect) { g_enc[1] += (PINC & _BV(PC1)) ? 1 : -1; }
ISR(INT2_vect) { g_enc[2] += (PINC & _BV(PC2)) ? 1 : -1; }
ISR(INT3_vect) { g_enc[3] += (PINC & _BV(PC3)) ? 1 : -1; }

void encoders_init() {
  DDRD &= (uint8_t)~0x0F;
  DDRC &= (uint8_t)~0x0F;
  EICRA = _BV(ISC01) | _BV(ISC00) | _BV(ISC11) | _BV(ISC10) | _BV(ISC21) | _BV(ISC20) | _BV(ISC31) | _BV(ISC30);
  EIFR = 0x0F;
  EIMSK |= 0x0F;
}

void encoders_read(int32_t out[4]) {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    for (uint8_t i = 0; i < 4; i++) out[i] = g_enc[i];
  }
}

// ---- wheel loops ------------------------------------------------------------------------
void wheels_init(Wheels &w) {
  for (uint8_t i = 0; i < 4; i++) {
    w.target[i] = 0;
    w.integ[i] = 0;
    w.out[i] = 0;
    for (uint8_t k = 0; k < WHEEL_MEAS_TAPS; k++) w.hist[i][k] = 0;
  }
}

void wheels_stop(Wheels &w) {
  for (uint8_t i = 0; i < 4; i++) w.target[i] = 0;
}

void wheels_tick(Wheels &w, const int32_t enc[4], uint8_t dt_ms) {
  const float dt = dt_ms / 1000.0f;
  for (uint8_t i = 0; i < 4; i++) {
    for (uint8_t k = 0; k + 1 < WHEEL_MEAS_TAPS; k++) w.hist[i][k] = w.hist[i][k + 1];
    w.hist[i][WHEEL_MEAS_TAPS - 1] = enc[i];
    const float meas = (float)(w.hist[i][WHEEL_MEAS_TAPS - 1] - w.hist[i][0]) * 2.0f * (float)M_PI /
                       ARA_ENCODER_CPR / (dt * (WHEEL_MEAS_TAPS - 1));
    const float tgt = w.target[i];
    if (tgt == 0.0f) {
      w.integ[i] = 0;
      w.out[i] = 0;
      continue;
    }
    const float e = tgt - meas;
    float in = w.integ[i] + g_gains.wheel_ki * e * dt;
    w.integ[i] = in < -100.0f ? -100.0f : (in > 100.0f ? 100.0f : in);
    float u = (OUT_MAX / WHEEL_WMAX_RAD_S) * tgt + g_gains.wheel_kp * e + w.integ[i];
    u = u < -OUT_MAX ? -OUT_MAX : (u > OUT_MAX ? OUT_MAX : u);
    w.out[i] = (int16_t)u;
  }
}
