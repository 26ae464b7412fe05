#include "imu.h"

#include <Arduino.h>
#include "config.h"

static int32_t adc_mv(uint8_t ch) { return ((int32_t)analogRead(ch) * 5000L) / 1024; }

bool AnalogImu::read(ImuSample &s) {
  int32_t g = adc_mv(ADC_GYRO_Z);
  // A rail-stuck output means a broken sensor or wire.
  bool ok = g > 20 && g < 4980;
  s.gyro_z_mrad_s = (int16_t)((g - ARA_GYRO_MV_AT_0) * ARA_GYRO_URAD_S_PER_MV / 1000L);
  for (uint8_t k = 0; k < 3; k++) {
    int32_t a = adc_mv((uint8_t)(ADC_ACC_X + k));
    ok = ok && a > 20 && a < 4980;
    s.acc_cm_s2[k] = (int16_t)((a - ARA_ACC_MV_AT_0) * (ARA_ACC_UM_S2_PER_MV / 100) / 100L);
  }
  return ok;
}
