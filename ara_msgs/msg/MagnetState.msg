# The state of one foot's magnetic array, as reported by the firmware (ara_magnet/arduino_bridge).

uint8 FRONT=0
uint8 REAR=1

uint8 UNTOUCHED=0   # array held 1.0 mm above the steel: the wheels drive
uint8 TOUCHED=1     # array on the steel (0 mm): full holding force
uint8 MOVING=2      # travelling between setpoints
uint8 FAULT=3       # sensor out of range, stalled motor, link lost ...

std_msgs/Header header
uint8 foot                      # FRONT or REAR
uint8 mode                      # UNTOUCHED, TOUCHED, MOVING or FAULT
uint8 requested_mode            # the mode last commanded
float32[2] distance_mm          # [mm] gap at the array's two side sensors, 0 = touching
float32 setpoint_mm             # [mm] the gap the PID holds
bool on_surface                 # both sensors in range: the foot is over steel
string fault                    # empty when none
