// host_shim.cpp - the firmware's portable modules (framing, magnet control) built for the host
// as a shared library, so tests can drive the exact C++ the AVR runs against the Python model.
#include <string.h>

#include "../src/frame.h"
#include "../src/magnet.h"

Gains g_gains = {40.0f, 10.0f, 0.0f, 60.0f, 10.0f, 40.0f, 8.0f};

extern "C" {
void *dec_new() { return new FrameDecoder(); }
void dec_free(void *d) { delete static_cast<FrameDecoder *>(d); }
// Feeds one byte; returns 1 and fills the frame when one completes.
int dec_feed(void *d, uint8_t b, uint8_t *out) {
  FrameDecoder *f = static_cast<FrameDecoder *>(d);
  if (!f->feed(b)) return 0;
  out[0] = f->seq;
  out[1] = f->type;
  out[2] = f->len;
  memcpy(out + 3, f->payload, f->len);
  return 1;
}
int dec_more(void *d, uint8_t *out) {
  FrameDecoder *f = static_cast<FrameDecoder *>(d);
  if (!f->more()) return 0;
  out[0] = f->seq;
  out[1] = f->type;
  out[2] = f->len;
  memcpy(out + 3, f->payload, f->len);
  return 1;
}
void dec_stats(void *d, uint16_t *out) {
  FrameDecoder *f = static_cast<FrameDecoder *>(d);
  out[0] = f->stats.crc_errors;
  out[1] = f->stats.dropped_bytes;
  out[2] = f->stats.frames;
}
uint16_t host_adc_to_um(uint16_t c) { return adc_to_um(c); }
uint16_t host_crc16(const uint8_t *p, uint8_t n) { return ara_crc16(p, n, ARA_CRC_INIT); }

void *foot_new() {
  Foot *f = new Foot();
  foot_init(*f);
  return f;
}
void foot_free(void *f) { delete static_cast<Foot *>(f); }
void foot_set_dist(void *f, uint16_t d0, uint16_t d1) {
  static_cast<Foot *>(f)->dist[0] = d0;
  static_cast<Foot *>(f)->dist[1] = d1;
}
void host_foot_tick(void *f, uint8_t dt_ms) { foot_tick(*static_cast<Foot *>(f), dt_ms); }
uint8_t host_foot_command(void *f, void *partner, uint8_t mode, uint16_t sp) {
  return foot_command(*static_cast<Foot *>(f), *static_cast<Foot *>(partner), mode, sp);
}
// mode, requested, setpoint_um, faults, out0, out1
void foot_get(void *fp, int32_t *out) {
  Foot *f = static_cast<Foot *>(fp);
  out[0] = f->mode;
  out[1] = f->requested;
  out[2] = f->setpoint_um;
  out[3] = f->faults;
  out[4] = f->out[0];
  out[5] = f->out[1];
}
}
