// magnet.cpp - the paper's magnetic-array distance control, done so that it is safe:
// PID on the mean of the two side sensors (derivative on measurement, integral separation +
// clamping against windup), tilt correction from their difference (the symmetric design),
// motor deadband compensation, "reached" detection with a hold time, stall detection.
#include "magnet.h"

#include <math.h>

void foot_init(Foot &f) {
  f.mode = ARA_MODE_MOVING;
  f.requested = ARA_MODE_NONE;
  f.setpoint_um = 0;
  f.dist[0] = f.dist[1] = ARA_DIST_INVALID;
  f.faults = 0;
  f.stall_latched = false;
  f.integ = 0;
  f.prev_mean = 0;
  f.have_prev = false;
  f.hold_ms = 0;
  f.stall_ms = 0;
  f.stall_ref_um = 0;
  f.out[0] = f.out[1] = 0;
}

uint16_t adc_to_um(uint16_t counts) {
  int32_t uv = ((int32_t)counts * 78125L) / 16;  // 5 V / 1024 = 78125/16 uV per count
  if (uv >= (int32_t)ARA_DIST_OOR_MV * 1000L) return ARA_DIST_INVALID;
  int32_t um = (uv - (int32_t)ARA_DIST_MV_AT_0 * 1000L) / ARA_DIST_UV_PER_UM;
  return um < 0 ? 0 : (uint16_t)um;
}

static float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

void foot_tick(Foot &f, uint8_t dt_ms) {
  const float dt = dt_ms / 1000.0f;
  bool v0 = f.dist[0] != ARA_DIST_INVALID, v1 = f.dist[1] != ARA_DIST_INVALID;
  f.faults = (uint8_t)((f.faults & ~ARA_FOOT_FAULT_SENSOR) | (v0 != v1 ? ARA_FOOT_FAULT_SENSOR : 0));
  if (f.stall_latched) {
    f.out[0] = f.out[1] = 0;
    f.mode = ARA_MODE_FAULT;
    return;
  }
  if (f.requested == ARA_MODE_NONE) {
    // Since boot nobody commanded this array: never move it by ourselves.
    f.out[0] = f.out[1] = 0;
    if (v0 && v1) f.mode = (0.5f * (f.dist[0] + f.dist[1]) < ARA_TOUCH_TOL_UM) ? ARA_MODE_TOUCHED : ARA_MODE_MOVING;
    return;
  }
  if (!(v0 && v1)) {
    // No measurement (foot in the air, or a sensor lost): hold still, keep the mode and restart
    // the PID cleanly once the surface is back.
    f.out[0] = f.out[1] = 0;
    f.integ = 0;
    f.have_prev = false;
    f.hold_ms = 0;
    f.stall_ms = 0;
    return;
  }
  const float mean = 0.5f * (f.dist[0] + f.dist[1]);
  const float sp = f.setpoint_um;
  const bool touched_goal = f.requested == ARA_MODE_TOUCHED && f.setpoint_um == 0;
  const float err_mm = ((touched_goal ? (float)TOUCH_AIM_UM : sp) - mean) / 1000.0f;
  if (touched_goal) {
    // Keep pressing until the array has sat on the steel for the hold time; then the
    // self-locking screws hold without current. Leave TOUCHED only well above the tolerance
    // (hysteresis against sensor noise).
    bool hold_still = f.mode == ARA_MODE_TOUCHED && mean < 4.0f * ARA_TOUCH_TOL_UM;
    if (!hold_still) {
      if (mean < ARA_TOUCH_TOL_UM) {
        f.hold_ms = (uint16_t)(f.hold_ms + dt_ms);
        if (f.hold_ms >= ARA_REACHED_HOLD_MS) {
          f.mode = ARA_MODE_TOUCHED;
          hold_still = true;
        }
      } else {
        f.hold_ms = 0;
      }
    }
    if (hold_still) {
      f.out[0] = f.out[1] = 0;
      f.integ = 0;
      f.prev_mean = mean;
      f.have_prev = true;
      f.stall_ms = 0;
      return;
    }
    f.mode = ARA_MODE_MOVING;
  }
  const float deriv = f.have_prev ? -g_gains.kd * (mean - f.prev_mean) / 1000.0f / dt : 0.0f;
  f.prev_mean = mean;
  f.have_prev = true;
  const float u_unsat = g_gains.kp * err_mm + f.integ + deriv;
  const bool saturated = fabsf(u_unsat) >= OUT_MAX && ((u_unsat > 0) == (err_mm > 0));
  if (fabsf(err_mm) * 1000.0f < INTEG_BAND_UM && !saturated)
    f.integ = clampf(f.integ + g_gains.ki * err_mm * dt, -OUT_MAX, OUT_MAX);
  const float u = clampf(g_gains.kp * err_mm + f.integ + deriv, -OUT_MAX, OUT_MAX);
  const float tilt = g_gains.tilt_kp * ((float)f.dist[1] - (float)f.dist[0]) / 1000.0f;
  float maxabs = 0;
  for (uint8_t s = 0; s < 2; s++) {
    float v = u + (s == 0 ? tilt : -tilt);
    if (fabsf(v) < 1.0f) {
      v = 0;
    } else {
      // Deadband compensation: below its static friction the motor does not turn at all.
      float a = g_gains.deadband_pwm + fabsf(v) * (OUT_MAX - g_gains.deadband_pwm) / OUT_MAX;
      v = v > 0 ? a : -a;
    }
    v = clampf(v, -OUT_MAX, OUT_MAX);
    f.out[s] = (int16_t)v;
    if (fabsf(v) > maxabs) maxabs = fabsf(v);
  }
  if (touched_goal) {
    // reached above, while pressing
  } else if (fabsf(sp - mean) <= ARA_REACHED_TOL_UM) {
    f.hold_ms = (uint16_t)(f.hold_ms + dt_ms);
    if (f.hold_ms >= ARA_REACHED_HOLD_MS) f.mode = f.requested;
  } else {
    f.hold_ms = 0;
    if (f.mode != f.requested || fabsf(sp - mean) > 4.0f * ARA_REACHED_TOL_UM) f.mode = ARA_MODE_MOVING;
  }
  if (maxabs >= STALL_PWM) {
    if (f.stall_ms == 0) f.stall_ref_um = mean;
    f.stall_ms = (uint16_t)(f.stall_ms + dt_ms);
    if (f.stall_ms >= STALL_WINDOW_MS) {
      if (fabsf(mean - f.stall_ref_um) < STALL_MOVE_UM) {
        f.stall_latched = true;
        f.faults |= ARA_FOOT_FAULT_STALL;
        f.out[0] = f.out[1] = 0;
        f.mode = ARA_MODE_FAULT;
      }
      f.stall_ms = 0;
    }
  } else {
    f.stall_ms = 0;
  }
}

uint8_t foot_command(Foot &f, const Foot &partner, uint8_t mode, uint16_t sp) {
  if ((mode != ARA_MODE_UNTOUCHED && mode != ARA_MODE_TOUCHED) ||
      (sp != ARA_SETPOINT_DEFAULT && sp > ARA_MAX_SETPOINT_UM))
    return ARA_ACK_BAD_ARG;
  if (sp == ARA_SETPOINT_DEFAULT) sp = mode == ARA_MODE_UNTOUCHED ? ARA_UNTOUCHED_SETPOINT_UM : ARA_TOUCHED_SETPOINT_UM;
  // The interlock: never lift the only foot on the steel off it.
  if (sp > 0 && !partner.on_surface()) return ARA_ACK_INTERLOCK;
  if (f.requested != mode || f.setpoint_um != sp) {
    f.hold_ms = 0;
    f.mode = ARA_MODE_MOVING;
  }
  f.requested = mode;
  f.setpoint_um = sp;
  f.stall_latched = false;
  f.stall_ms = 0;
  f.faults &= (uint8_t)~ARA_FOOT_FAULT_STALL;
  return ARA_ACK_OK;
}
