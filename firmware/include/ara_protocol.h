/*
 * ara_protocol.h - the one source of the ARA serial protocol's constants.
 *
 * Shared by the firmware (src/), the simavr harness (sim/) and, through a test that parses
 * this file, the Python side (ara_magnet/protocol.py). Keep every value a plain
 * `#define NAME <integer>` on one line: the Python test reads them with a regular expression.
 * See PROTOCOL.md for the framing and the payload layouts.
 */
#ifndef ARA_PROTOCOL_H
#define ARA_PROTOCOL_H

/* ---- link ---------------------------------------------------------------------------- */
#define ARA_PROTO_VERSION 1
#define ARA_BAUD 115200
#define ARA_SYNC0 0xA5
#define ARA_SYNC1 0x5A
#define ARA_HEADER_LEN 5          /* sync0 sync1 len seq type */
#define ARA_CRC_LEN 2             /* CRC-16/CCITT-FALSE, little endian, over len..payload */
#define ARA_CRC_POLY 0x1021
#define ARA_CRC_INIT 0xFFFF
#define ARA_MAX_PAYLOAD 96
#define ARA_WATCHDOG_MS 250       /* no valid frame for this long -> wheels stop */
#define ARA_TELEMETRY_PERIOD_MS 16 /* 62.5 Hz */

/* ---- message types: host -> firmware --------------------------------------------------- */
#define ARA_MSG_HELLO 0x01        /* u8 version */
#define ARA_MSG_HEARTBEAT 0x02    /* empty */
#define ARA_MSG_SET_MAGNET 0x03   /* u8 foot, u8 mode, u16 setpoint_um (ARA_SETPOINT_DEFAULT) */
#define ARA_MSG_SET_WHEELS 0x04   /* i16 x4 wheel speed [mrad/s]: FL FR RL RR */
#define ARA_MSG_PARAM_GET 0x05    /* u8 id */
#define ARA_MSG_PARAM_SET 0x06    /* u8 id, f32 value */
#define ARA_MSG_RESET 0x07        /* empty: clear faults, counters, wheel targets; magnets untouched */

/* ---- message types: firmware -> host --------------------------------------------------- */
#define ARA_MSG_HELLO_REPLY 0x81  /* u8 version, u16 watchdog_ms, u8 telemetry_period_ms */
#define ARA_MSG_ACK 0x82          /* u8 acked_seq, u8 acked_type, u8 status, u8 detail */
#define ARA_MSG_TELEMETRY 0x83    /* see PROTOCOL.md, ARA_TELEMETRY_LEN bytes */
#define ARA_MSG_PARAM_VALUE 0x84  /* u8 id, f32 value */

#define ARA_TELEMETRY_LEN 62
#define ARA_HELLO_REPLY_LEN 4
#define ARA_ACK_LEN 4

/* ---- ack status -------------------------------------------------------------------------- */
#define ARA_ACK_OK 0
#define ARA_ACK_INTERLOCK 1       /* release refused: the partner foot is not on a surface */
#define ARA_ACK_BAD_ARG 2
#define ARA_ACK_BAD_VERSION 3
#define ARA_ACK_UNKNOWN_TYPE 4
#define ARA_ACK_FAULT 5           /* the array is faulted (detail = foot fault flags) */
#define ARA_ACK_NO_HELLO 6        /* a command before the version handshake */

/* ---- feet and magnet modes (same values as ara_msgs/MagnetState) ------------------------- */
#define ARA_FOOT_FRONT 0
#define ARA_FOOT_REAR 1
#define ARA_MODE_UNTOUCHED 0
#define ARA_MODE_TOUCHED 1
#define ARA_MODE_MOVING 2
#define ARA_MODE_FAULT 3
#define ARA_MODE_NONE 0xFF        /* requested_mode before any command since boot */
#define ARA_SETPOINT_DEFAULT 0xFFFF
#define ARA_UNTOUCHED_SETPOINT_UM 1000
#define ARA_TOUCHED_SETPOINT_UM 0
#define ARA_MAX_SETPOINT_UM 5000
#define ARA_DIST_INVALID 0xFFFF   /* sensor out of range: no steel under it */
#define ARA_REACHED_TOL_UM 50     /* |gap - setpoint| within this for ARA_REACHED_HOLD_MS */
#define ARA_REACHED_HOLD_MS 60
#define ARA_TOUCH_TOL_UM 30       /* touched: mean gap below this */

/* ---- per-foot fault flags (u8) ----------------------------------------------------------- */
#define ARA_FOOT_FAULT_STALL 0x01   /* motor driven, gap not moving */
#define ARA_FOOT_FAULT_SENSOR 0x02  /* one side sensor in range, the other not */
#define ARA_FOOT_FAULT_INJECTED 0x80 /* test hook of the fake only */

/* ---- global fault flags (u16) ------------------------------------------------------------ */
#define ARA_FAULT_WATCHDOG 0x0001   /* wheels stopped: no valid frame for ARA_WATCHDOG_MS */
#define ARA_FAULT_IMU 0x0002
#define ARA_FAULT_NO_HELLO 0x0004   /* no handshake since boot */

/* ---- parameters (PARAM_GET / PARAM_SET ids) ----------------------------------------------- */
#define ARA_PARAM_KP 0
#define ARA_PARAM_KI 1
#define ARA_PARAM_KD 2
#define ARA_PARAM_TILT_KP 3
#define ARA_PARAM_WHEEL_KP 4
#define ARA_PARAM_WHEEL_KI 5
#define ARA_PARAM_DEADBAND_PWM 6
#define ARA_PARAM_COUNT 7

/* ---- hardware scaling --------------------------------------------------------------------- */
#define ARA_ENCODER_CPR 360        /* counts per wheel revolution (A rising edges) */
#define ARA_PID_PERIOD_US 2000     /* magnet PID rate: 500 Hz */
#define ARA_WHEEL_PERIOD_MS 10     /* wheel velocity loop: 100 Hz */
#define ARA_DIST_MV_AT_0 500       /* distance sensor: 0.5 V at 0 mm */
#define ARA_DIST_UV_PER_UM 400     /* ... 0.4 V per mm */
#define ARA_DIST_RANGE_UM 10000    /* ... valid 0..10 mm; out of range reads >= 4.9 V */
#define ARA_DIST_OOR_MV 4900
#define ARA_GYRO_MV_AT_0 2500      /* analog gyro z: 2.5 V at rest */
#define ARA_GYRO_URAD_S_PER_MV 4000 /* 4 mrad/s per mV (+-10 rad/s full scale) */
#define ARA_ACC_MV_AT_0 2500       /* analog accelerometer: 2.5 V at 0 */
#define ARA_ACC_UM_S2_PER_MV 20000  /* 20 mm/s^2 per mV (+-5 g) */

#endif /* ARA_PROTOCOL_H */
