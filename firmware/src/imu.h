// imu.h - the IMU behind a small interface, so that the robot's I2C IMU can replace the
// analog one the firmware-in-the-loop harness models without touching the rest.
#ifndef ARA_IMU_H
#define ARA_IMU_H

#include <stdint.h>

struct ImuSample {
  int16_t gyro_z_mrad_s;
  int16_t acc_cm_s2[3];
};

class Imu {
 public:
  virtual bool begin() = 0;
  // Fills s; false when the sensor does not answer or reads implausible values.
  virtual bool read(ImuSample &s) = 0;
};

// Analog gyro (z) + 3-axis analog accelerometer on A4..A7 (ratiometric to 5 V).
class AnalogImu : public Imu {
 public:
  bool begin() override { return true; }
  bool read(ImuSample &s) override;
};

#endif
