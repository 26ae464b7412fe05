# DYNAMIXEL X series (e.g. XM540-W270-R), Protocol 2.0 control table.
# address: [byte address, size in bytes]; units convert a register value to SI.
model: x_series
model_number: 1120                 # XM540-W270
position_ticks_per_rad: 651.898648  # [tick/rad] 4096 per turn
velocity_unit: 0.0239808239        # [rad/s] per unit (0.229 rev/min)
acceleration_unit: 0.3745318       # [rad/s^2] per unit (214.577 rev/min^2)
current_unit: 0.00269              # [A] per unit (2.69 mA)
position_range: [0, 4095]          # [tick] (position control mode, one turn)
max_velocity: 128                  # [unit] velocity limit
addresses:
  model_number: [0, 2]
  id: [7, 1]
  operating_mode: [11, 1]
  velocity_limit: [44, 4]
  max_position_limit: [48, 4]
  min_position_limit: [52, 4]
  shutdown: [63, 1]
  torque_enable: [64, 1]
  hardware_error_status: [70, 1]
  profile_acceleration: [108, 4]
  profile_velocity: [112, 4]
  goal_position: [116, 4]
  moving: [122, 1]
  present_current: [126, 2]
  present_velocity: [128, 4]
  present_position: [132, 4]
  present_input_voltage: [144, 2]
  present_temperature: [146, 1]
