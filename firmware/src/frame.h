// frame.h - the protocol's framing (PROTOCOL.md): encoder and resynchronising decoder.
#ifndef ARA_FRAME_H
#define ARA_FRAME_H

#include <stdint.h>
#include "../include/ara_protocol.h"

uint16_t ara_crc16(const uint8_t *data, uint8_t len, uint16_t crc);

// Writes a whole frame into out (ARA_HEADER_LEN + len + ARA_CRC_LEN bytes); returns its length.
uint8_t ara_encode(uint8_t *out, uint8_t seq, uint8_t type, const uint8_t *payload, uint8_t len);

struct FrameStats {
  uint16_t crc_errors;     // bad CRC or impossible length
  uint16_t dropped_bytes;  // bytes discarded while resynchronising
  uint16_t frames;         // good frames
};

// Byte-at-a-time decoder. On a bad length or CRC it drops only the first sync byte and rescans
// the rest, so a good frame hidden behind a corrupted one is still found (same as protocol.py).
class FrameDecoder {
 public:
  FrameDecoder() : n_(0) { stats.crc_errors = stats.dropped_bytes = stats.frames = 0; }
  // Feed one byte; returns true when a good frame is available in seq/type/payload/len.
  bool feed(uint8_t b);
  // After a frame: another one may already be complete in the buffer (found by a rescan).
  bool more() { return scan(); }
  void reset() { n_ = 0; }
  uint8_t seq, type, len;
  uint8_t payload[ARA_MAX_PAYLOAD];
  FrameStats stats;

 private:
  bool scan();
  void drop(uint8_t k);
  uint8_t buf_[ARA_HEADER_LEN + ARA_MAX_PAYLOAD + ARA_CRC_LEN];
  uint8_t n_;
};

#endif
