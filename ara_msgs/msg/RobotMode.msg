# The switching controller's state (ara_switching/switching_controller), published on every change.

uint8 IDLE=0        # no mission running
uint8 MOBILE=1      # driving along the coverage path (mobile transformation)
uint8 ASSESS=2      # stopped, waiting for consistent surface assessments
uint8 INCHWORM=3    # executing an inch-worm jump
uint8 HOLD=4        # wheels stopped, magnets held; leaving needs an explicit resume
uint8 DONE=5        # mission finished
uint8 APPROACH=6    # driving approach_distance slowly towards a foothold the arm can reach, then ASSESS again

std_msgs/Header header
uint8 state
uint8 previous_state
string state_name               # e.g. "MOBILE"
string event                    # the event that caused the change
string reason                   # why (human readable)
