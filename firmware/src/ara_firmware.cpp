// ara_firmware.cpp - the ARA robot's Arduino Mega 2560 firmware (the low-level control of the
// paper's Fig. "control structure"): magnetic-array distance control for both feet, wheel
// velocity loops from encoder interrupts, the IMU, and the framed serial protocol of
// ../PROTOCOL.md with a watchdog and the release interlock.
#include <Arduino.h>
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include <string.h>

#include "config.h"
#include "drive.h"
#include "frame.h"
#include "imu.h"
#include "magnet.h"

Gains g_gains = {40.0f, 10.0f, 0.0f, 60.0f, 10.0f, 40.0f, 8.0f};

static Foot g_feet[2];
static Wheels g_wheels;
static AnalogImu g_imu_dev;
static Imu &g_imu = g_imu_dev;
static ImuSample g_imu_sample;
static FrameDecoder g_dec;
static uint8_t g_tx_seq;
static bool g_hello;
static uint16_t g_faults = ARA_FAULT_NO_HELLO;
static uint32_t g_last_rx_ms;
static volatile uint8_t g_pid_ticks;  // 2 ms ticks from timer 2, consumed by loop()
static uint8_t g_wheel_ctr, g_tel_ctr;

ISR(TIMER2_COMPA_vect) { g_pid_ticks++; }

static void put16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); }
static void put32(uint8_t *p, uint32_t v) { put16(p, (uint16_t)v); put16(p + 2, (uint16_t)(v >> 16)); }

static void send(uint8_t type, const uint8_t *payload, uint8_t len) {
  uint8_t out[ARA_HEADER_LEN + ARA_MAX_PAYLOAD + ARA_CRC_LEN];
  uint8_t n = ara_encode(out, ++g_tx_seq, type, payload, len);
  Serial.write(out, n);
}

static void send_ack(uint8_t seq, uint8_t type, uint8_t status, uint8_t detail) {
  uint8_t p[ARA_ACK_LEN] = {seq, type, status, detail};
  send(ARA_MSG_ACK, p, ARA_ACK_LEN);
}

static float *param_ptr(uint8_t id) {
  switch (id) {
    case ARA_PARAM_KP: return &g_gains.kp;
    case ARA_PARAM_KI: return &g_gains.ki;
    case ARA_PARAM_KD: return &g_gains.kd;
    case ARA_PARAM_TILT_KP: return &g_gains.tilt_kp;
    case ARA_PARAM_WHEEL_KP: return &g_gains.wheel_kp;
    case ARA_PARAM_WHEEL_KI: return &g_gains.wheel_ki;
    case ARA_PARAM_DEADBAND_PWM: return &g_gains.deadband_pwm;
    default: return nullptr;
  }
}

static void send_param(uint8_t id) {
  uint8_t p[5];
  p[0] = id;
  memcpy(p + 1, param_ptr(id), 4);  // AVR float = IEEE-754 binary32, little endian
  send(ARA_MSG_PARAM_VALUE, p, 5);
}

static void handle_frame() {
  const uint8_t seq = g_dec.seq, type = g_dec.type, len = g_dec.len;
  const uint8_t *pl = g_dec.payload;
  g_last_rx_ms = millis();
  g_faults &= (uint16_t)~ARA_FAULT_WATCHDOG;
  switch (type) {
    case ARA_MSG_HELLO: {
      if (len != 1 || pl[0] != ARA_PROTO_VERSION) {
        send_ack(seq, type, ARA_ACK_BAD_VERSION, ARA_PROTO_VERSION);
        return;
      }
      g_hello = true;
      g_faults &= (uint16_t)~ARA_FAULT_NO_HELLO;
      uint8_t p[ARA_HELLO_REPLY_LEN] = {ARA_PROTO_VERSION, 0, 0, ARA_TELEMETRY_PERIOD_MS};
      put16(p + 1, ARA_WATCHDOG_MS);
      send(ARA_MSG_HELLO_REPLY, p, ARA_HELLO_REPLY_LEN);
      return;
    }
    case ARA_MSG_HEARTBEAT:
      return;
    case ARA_MSG_SET_MAGNET:
    case ARA_MSG_SET_WHEELS:
    case ARA_MSG_PARAM_GET:
    case ARA_MSG_PARAM_SET:
    case ARA_MSG_RESET:
      break;
    default:
      send_ack(seq, type, ARA_ACK_UNKNOWN_TYPE, 0);
      return;
  }
  if (!g_hello) {
    send_ack(seq, type, ARA_ACK_NO_HELLO, 0);
    return;
  }
  switch (type) {
    case ARA_MSG_SET_MAGNET: {
      if (len != 4 || pl[0] > 1) {
        send_ack(seq, type, ARA_ACK_BAD_ARG, 0);
        return;
      }
      uint8_t foot = pl[0];
      uint16_t sp = (uint16_t)(pl[2] | ((uint16_t)pl[3] << 8));
      uint8_t st = foot_command(g_feet[foot], g_feet[1 - foot], pl[1], sp);
      send_ack(seq, type, st, foot);
      return;
    }
    case ARA_MSG_SET_WHEELS: {
      if (len != 8) {
        send_ack(seq, type, ARA_ACK_BAD_ARG, 0);
        return;
      }
      for (uint8_t i = 0; i < 4; i++) {
        int16_t v = (int16_t)(pl[2 * i] | ((uint16_t)pl[2 * i + 1] << 8));
        g_wheels.target[i] = v / 1000.0f;
      }
      send_ack(seq, type, ARA_ACK_OK, 0);
      return;
    }
    case ARA_MSG_PARAM_GET:
      if (len != 1 || pl[0] >= ARA_PARAM_COUNT) {
        send_ack(seq, type, ARA_ACK_BAD_ARG, 0);
        return;
      }
      send_param(pl[0]);
      return;
    case ARA_MSG_PARAM_SET: {
      float v;
      if (len != 5 || pl[0] >= ARA_PARAM_COUNT) {
        send_ack(seq, type, ARA_ACK_BAD_ARG, 0);
        return;
      }
      memcpy(&v, pl + 1, 4);
      if (!(v >= 0.0f && v <= 1000.0f)) {  // also false for NaN
        send_ack(seq, type, ARA_ACK_BAD_ARG, pl[0]);
        return;
      }
      *param_ptr(pl[0]) = v;
      send_ack(seq, type, ARA_ACK_OK, pl[0]);
      send_param(pl[0]);
      return;
    }
    case ARA_MSG_RESET:
      // Faults, counters, wheels. The magnets keep their state: they never move by themselves.
      wheels_stop(g_wheels);
      for (uint8_t k = 0; k < 2; k++) {
        g_feet[k].stall_latched = false;
        g_feet[k].faults = 0;
      }
      g_dec.stats.crc_errors = g_dec.stats.dropped_bytes = g_dec.stats.frames = 0;
      send_ack(seq, type, ARA_ACK_OK, 0);
      return;
    default:
      return;
  }
}

static void send_telemetry() {
  uint8_t p[ARA_TELEMETRY_LEN];
  int32_t enc[4];
  encoders_read(enc);
  put32(p, millis());
  uint8_t o = 4;
  for (uint8_t k = 0; k < 2; k++) {
    const Foot &f = g_feet[k];
    put16(p + o, f.dist[0]);
    put16(p + o + 2, f.dist[1]);
    put16(p + o + 4, f.setpoint_um);
    p[o + 6] = f.mode;
    p[o + 7] = f.requested;
    p[o + 8] = f.faults;
    put16(p + o + 9, (uint16_t)f.out[0]);
    put16(p + o + 11, (uint16_t)f.out[1]);
    o = (uint8_t)(o + 13);
  }
  for (uint8_t i = 0; i < 4; i++, o = (uint8_t)(o + 4)) put32(p + o, (uint32_t)enc[i]);
  put16(p + o, (uint16_t)g_imu_sample.gyro_z_mrad_s);
  for (uint8_t k = 0; k < 3; k++) put16(p + o + 2 + 2 * k, (uint16_t)g_imu_sample.acc_cm_s2[k]);
  o = (uint8_t)(o + 8);
  put16(p + o, g_faults);
  put16(p + o + 2, g_dec.stats.crc_errors);
  put16(p + o + 4, g_dec.stats.dropped_bytes);
  put16(p + o + 6, g_dec.stats.frames);
  send(ARA_MSG_TELEMETRY, p, ARA_TELEMETRY_LEN);
}

void setup() {
  for (uint8_t k = 0; k < 2; k++) foot_init(g_feet[k]);
  wheels_init(g_wheels);
  motors_init();
  encoders_init();
  if (!g_imu.begin()) g_faults |= ARA_FAULT_IMU;
  Serial.begin(ARA_BAUD);
  // Timer 2, CTC, prescaler 256, OCR2A = 124: the 2 ms PID clock (500 Hz).
  TCCR2A = _BV(WGM21);
  TCCR2B = _BV(CS22) | _BV(CS21);
  OCR2A = (uint8_t)(F_CPU / 256 / (1000000UL / ARA_PID_PERIOD_US) - 1);
  TIMSK2 = _BV(OCIE2A);
  g_last_rx_ms = millis();
}

static void control_tick() {
  // Sample both arrays, run both PIDs, drive the motors.
  for (uint8_t k = 0; k < 2; k++) {
    for (uint8_t s = 0; s < 2; s++) g_feet[k].dist[s] = adc_to_um((uint16_t)analogRead(ADC_DIST(k, s)));
    foot_tick(g_feet[k], ARA_PID_PERIOD_US / 1000);
    for (uint8_t s = 0; s < 2; s++) motor_set(MOTOR_ARRAY(k, s), g_feet[k].out[s]);
  }
  if (++g_wheel_ctr >= ARA_WHEEL_PERIOD_MS * 1000 / ARA_PID_PERIOD_US) {
    g_wheel_ctr = 0;
    int32_t enc[4];
    encoders_read(enc);
    if (millis() - g_last_rx_ms > ARA_WATCHDOG_MS) {
      // Watchdog: no valid frame -> the wheels stop. The magnets keep their state.
      wheels_stop(g_wheels);
      g_faults |= ARA_FAULT_WATCHDOG;
    }
    wheels_tick(g_wheels, enc, ARA_WHEEL_PERIOD_MS);
    for (uint8_t i = 0; i < 4; i++) motor_set(MOTOR_WHEEL(i), g_wheels.out[i]);
    if (g_imu.read(g_imu_sample))
      g_faults &= (uint16_t)~ARA_FAULT_IMU;
    else
      g_faults |= ARA_FAULT_IMU;
  }
  if (++g_tel_ctr >= ARA_TELEMETRY_PERIOD_MS * 1000 / ARA_PID_PERIOD_US) {
    g_tel_ctr = 0;
    send_telemetry();
  }
}

void loop() {
  while (Serial.available() > 0) {
    if (g_dec.feed((uint8_t)Serial.read())) {
      do handle_frame();
      while (g_dec.more());
    }
  }
  uint8_t ticks;
  cli();
  ticks = g_pid_ticks;
  g_pid_ticks = 0;
  sei();
  if (ticks) {
    control_tick();
    return;
  }
  // Nothing to do until the next interrupt (2 ms tick, a received byte, an encoder edge):
  // sleep. sei + sleep is atomic on the AVR, so a wake-up between the check and the sleep is
  // never lost.
  set_sleep_mode(SLEEP_MODE_IDLE);
  cli();
  if (!g_pid_ticks && !Serial.available()) {
    sleep_enable();
    sei();
    sleep_cpu();
    sleep_disable();
  }
  sei();
}
