#include "frame.h"

#include <string.h>

uint16_t ara_crc16(const uint8_t *data, uint8_t len, uint16_t crc) {
  for (uint8_t i = 0; i < len; i++) {
    crc ^= (uint16_t)data[i] << 8;
    for (uint8_t k = 0; k < 8; k++) crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ ARA_CRC_POLY) : (uint16_t)(crc << 1);
  }
  return crc;
}

uint8_t ara_encode(uint8_t *out, uint8_t seq, uint8_t type, const uint8_t *payload, uint8_t len) {
  out[0] = ARA_SYNC0;
  out[1] = ARA_SYNC1;
  out[2] = len;
  out[3] = seq;
  out[4] = type;
  if (len) memcpy(out + ARA_HEADER_LEN, payload, len);
  uint16_t crc = ara_crc16(out + 2, (uint8_t)(len + 3), ARA_CRC_INIT);
  out[ARA_HEADER_LEN + len] = (uint8_t)(crc & 0xFF);
  out[ARA_HEADER_LEN + len + 1] = (uint8_t)(crc >> 8);
  return (uint8_t)(ARA_HEADER_LEN + len + ARA_CRC_LEN);
}

void FrameDecoder::drop(uint8_t k) {
  memmove(buf_, buf_ + k, n_ - k);
  n_ = (uint8_t)(n_ - k);
}

bool FrameDecoder::feed(uint8_t b) {
  if (n_ >= sizeof(buf_)) {  // cannot happen (a full buffer is always resolved), but never overrun
    stats.dropped_bytes++;
    drop(1);
  }
  buf_[n_++] = b;
  return scan();
}

bool FrameDecoder::scan() {
  for (;;) {
    // Align on a sync pair.
    uint8_t i = 0;
    while (i < n_ && !(buf_[i] == ARA_SYNC0 && (i + 1 >= n_ || buf_[i + 1] == ARA_SYNC1))) i++;
    if (i) {
      stats.dropped_bytes += i;
      drop(i);
    }
    if (n_ < ARA_HEADER_LEN) return false;
    uint8_t l = buf_[2];
    if (l > ARA_MAX_PAYLOAD) {
      stats.crc_errors++;
      stats.dropped_bytes++;
      drop(1);
      continue;
    }
    uint8_t total = (uint8_t)(ARA_HEADER_LEN + l + ARA_CRC_LEN);
    if (n_ < total) return false;
    uint16_t crc = ara_crc16(buf_ + 2, (uint8_t)(l + 3), ARA_CRC_INIT);
    uint16_t got = (uint16_t)(buf_[ARA_HEADER_LEN + l] | ((uint16_t)buf_[ARA_HEADER_LEN + l + 1] << 8));
    if (crc != got) {
      stats.crc_errors++;
      stats.dropped_bytes++;
      drop(1);
      continue;
    }
    seq = buf_[3];
    type = buf_[4];
    len = l;
    memcpy(payload, buf_ + ARA_HEADER_LEN, l);
    stats.frames++;
    drop(total);
    return true;
  }
}
