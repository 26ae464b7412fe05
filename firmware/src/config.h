// config.h - pins, scaling and tuning of the ARA Arduino Mega 2560 firmware.
#ifndef ARA_CONFIG_H
#define ARA_CONFIG_H

#include <stdint.h>
#include "../include/ara_protocol.h"

// Eight H-bridge channels: PWM on timers 1/4/5 (8-bit phase-correct, prescaler 1: 31.4 kHz like
// the lab's sketch), direction on PORTA bit k (Arduino pins 22..29; 1 = lift / forward).
//   0 front array side 0  OC4A pin 6    4 wheel FL  OC5A pin 46
//   1 front array side 1  OC4B pin 7    5 wheel FR  OC5B pin 45
//   2 rear array side 0   OC4C pin 8    6 wheel RL  OC5C pin 44
//   3 rear array side 1   OC1A pin 11   7 wheel RR  OC1B pin 12
#define MOTOR_COUNT 8
#define MOTOR_ARRAY(foot, side) ((foot) * 2 + (side))
#define MOTOR_WHEEL(w) (4 + (w))

// Analog inputs: distance sensors A0..A3 (front side 0/1, rear side 0/1), gyro z A4,
// accelerometer x/y/z A5..A7.
#define ADC_DIST(foot, side) ((foot) * 2 + (side))
#define ADC_GYRO_Z 4
#define ADC_ACC_X 5

// Encoders: channel A on INT0..INT3 (pins 21, 20, 19, 18 = PD0..PD3), channel B on PC0..PC3
// (pins 37, 36, 35, 34). B high at A's rising edge = forward.

#define OUT_MAX 255.0f
#define TOUCH_AIM_UM (-200)       // touched: PID target below the surface, presses onto the stop
#define INTEG_BAND_UM 150         // integrate only this close to the setpoint (anti-windup)
#define STALL_PWM 30.0f           // stall suspected while driving at least this hard ...
#define STALL_WINDOW_MS 300       // ... and the gap moved less than STALL_MOVE_UM in this window
#define STALL_MOVE_UM 20
#define WHEEL_WMAX_RAD_S 12.0f    // nominal wheel speed at full PWM (feed-forward)
#define WHEEL_MEAS_TAPS 5         // wheel speed from counts over 4 wheel periods (40 ms)

struct Gains {
  float kp, ki, kd, tilt_kp, wheel_kp, wheel_ki, deadband_pwm;
};

extern Gains g_gains;

#endif
