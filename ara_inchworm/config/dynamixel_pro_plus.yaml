# DYNAMIXEL PRO+ (P series, e.g. PH54-200-S500-R), Protocol 2.0 control table.
# address: [byte address, size in bytes]; units convert a register value to SI.
model: pro_plus
model_number: 2020                 # PH54-200-S500-R
position_ticks_per_rad: 159154.943  # [tick/rad] the lab's scale rad * 500000 / pi
velocity_unit: 0.0010471976        # [rad/s] per unit (0.01 rev/min)
acceleration_unit: 0.0017453293    # [rad/s^2] per unit (1 rev/min^2)
current_unit: 0.001                # [A] per unit (1 mA)
position_range: [-501923, 501923]  # [tick]
max_velocity: 2920                 # [unit] velocity limit (29.2 rev/min)
addresses:
  model_number: [0, 2]
  id: [7, 1]
  operating_mode: [11, 1]
  velocity_limit: [44, 4]
  max_position_limit: [48, 4]
  min_position_limit: [52, 4]
  shutdown: [63, 1]
  torque_enable: [512, 1]
  hardware_error_status: [518, 1]
  profile_acceleration: [556, 4]
  profile_velocity: [560, 4]
  goal_position: [564, 4]
  moving: [570, 1]
  present_current: [574, 2]
  present_velocity: [576, 4]
  present_position: [580, 4]
  present_input_voltage: [592, 2]
  present_temperature: [594, 1]
