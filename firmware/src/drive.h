// drive.h - H-bridge outputs, wheel encoders and the wheel velocity loops.
#ifndef ARA_DRIVE_H
#define ARA_DRIVE_H

#include <stdint.h>
#include "config.h"

void motors_init();
void motor_set(uint8_t k, int16_t pwm);  // -255..255

void encoders_init();
void encoders_read(int32_t out[4]);      // atomic snapshot

struct Wheels {
  float target[4];                       // rad/s
  float integ[4];
  int16_t out[4];
  int32_t hist[4][WHEEL_MEAS_TAPS];
};

void wheels_init(Wheels &w);
void wheels_stop(Wheels &w);
void wheels_tick(Wheels &w, const int32_t enc[4], uint8_t dt_ms);

#endif
