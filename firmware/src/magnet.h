// magnet.h - distance control of one magnetic array (two side sensors, two lead-screw motors).
#ifndef ARA_MAGNET_H
#define ARA_MAGNET_H

#include <stdint.h>
#include "config.h"

struct Foot {
  uint8_t mode;           // ARA_MODE_*: the state reached (or MOVING / FAULT)
  uint8_t requested;      // ARA_MODE_NONE until the first command
  uint16_t setpoint_um;
  uint16_t dist[2];       // um, ARA_DIST_INVALID when out of range
  uint8_t faults;         // ARA_FOOT_FAULT_*
  bool stall_latched;
  float integ;
  float prev_mean;
  bool have_prev;
  uint16_t hold_ms;
  uint16_t stall_ms;
  float stall_ref_um;
  int16_t out[2];         // signed PWM per side, + lifts

  bool on_surface() const { return dist[0] != ARA_DIST_INVALID && dist[1] != ARA_DIST_INVALID; }
};

void foot_init(Foot &f);
// One PID period (dt_ms) on the distances already sampled into f.dist.
void foot_tick(Foot &f, uint8_t dt_ms);
// Accept a command; returns an ARA_ACK_* status (the interlock needs the partner foot).
uint8_t foot_command(Foot &f, const Foot &partner, uint8_t mode, uint16_t setpoint_um);
// ADC reading -> distance in um (integer math, no 32-bit overflow), ARA_DIST_INVALID out of range.
uint16_t adc_to_um(uint16_t counts);

#endif
