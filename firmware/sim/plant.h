/*
 * plant.h - constants of the plant model closed around the firmware in simavr
 * (sim/ara_sim.c) and around the fake Arduino (ara_magnet/plant.py). A test checks that the
 * two agree. One `#define NAME value` per line (floats allowed).
 */
#ifndef ARA_PLANT_H
#define ARA_PLANT_H

#define PLANT_DT_US 100              /* plant integration step [us] */
#define PLANT_GAP_MAX_MM 6.0         /* lead screw travel [mm] */
#define PLANT_SCREW_VMAX_MM_S 30.0   /* array speed at full PWM [mm/s] */
#define PLANT_MOTOR_TAU_S 0.015      /* array motor time constant [s] */
#define PLANT_DEADBAND_PWM 8.0       /* static friction: |pwm| below this does not move */
#define PLANT_SIDE1_GAIN 0.9         /* side 1 screw 10 % slower: the tilt loop has work */
#define PLANT_PULL_FACTOR 0.3        /* magnet pull slows lifting near steel ... */
#define PLANT_PULL_LENGTH_MM 0.3     /* ... decaying over this gap [mm] */
#define PLANT_SENSOR_NOISE_MV 3.0    /* distance sensor noise, 1 sigma [mV] */
#define PLANT_INITIAL_GAP_MM 0.0     /* both arrays start touched */
#define PLANT_WHEEL_WMAX_RAD_S 12.0  /* wheel speed at full PWM [rad/s] */
#define PLANT_WHEEL_TAU_S 0.05       /* wheel motor time constant [s] */
#define PLANT_WHEEL_RADIUS_M 0.05
#define PLANT_TRACK_M 0.30
#define PLANT_GRAVITY_M_S2 9.81

#endif
