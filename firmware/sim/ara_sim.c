/*
 * ara_sim.c - firmware in the loop: runs the ARA firmware ELF in simavr (ATmega2560, 16 MHz),
 * bridges UART0 to a pseudo-terminal and closes the loop with the plant of plant.h:
 *   array motors (PWM compare registers + direction latch, what the H-bridges see) -> lead
 *   screws -> gap -> distance-sensor voltages on ADC0..3 (with noise);
 *   wheel motors -> wheel speed -> quadrature encoder edges on INT0..3 / PC0..3;
 *   body yaw rate / gravity -> analog gyro and accelerometer on ADC4..7.
 * Simulated time is held to wall-clock time (the host talks to it in real time).
 *
 *   ara_sim [--link PATH] [--seed N] [--trace FILE] FIRMWARE.elf
 * stdout: "READY <pty>" once the link exists. stdin, one command a line:
 *   surface FOOT 0|1    foot over the steel or not (sensors out of range)
 *   stall FOOT 0|1      jam the foot's lead screws
 *   drop MS             close the pty (the link vanishes), reopen a new one after MS ms
 *   quit
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pty.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_irq.h"
#include "sim_cycle_timers.h"
#include "sim_time.h"

#define ADC_GYRO 4

#include "../include/ara_protocol.h"
#include "plant.h"

/* ATmega2560 data-space addresses (datasheet, register summary). */
#define ADDR_PORTA 0x22
static const uint16_t kOcrAddr[8] = {0xA8 /*OCR4AL*/, 0xAA /*OCR4BL*/, 0xAC /*OCR4CL*/, 0x88 /*OCR1AL*/,
                                     0x128 /*OCR5AL*/, 0x12A /*OCR5BL*/, 0x12C /*OCR5CL*/, 0x8A /*OCR1BL*/};

static avr_t *avr;
static volatile sig_atomic_t g_quit;

/* ---- plant ------------------------------------------------------------------------------ */
typedef struct {
  double gap[2], vel[2];
  int on_surface, stalled;
} array_t;
typedef struct {
  double omega, angle;
  long counts;
} wheel_t;
static array_t g_arr[2];
static wheel_t g_wheel[4];
static uint64_t g_rng = 0x9E3779B97F4A7C15ull;
static FILE *g_trace;
static uint64_t g_steps;

static double urand(void) {
  g_rng ^= g_rng >> 12;
  g_rng ^= g_rng << 25;
  g_rng ^= g_rng >> 27;
  return ((g_rng * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}
static double gauss(void) {
  double u1 = urand(), u2 = urand();
  if (u1 < 1e-300) u1 = 1e-300;
  return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}
static double effective(double pwm) {
  double a = fabs(pwm);
  if (a <= PLANT_DEADBAND_PWM) return 0.0;
  if (a > 255.0) a = 255.0;
  return copysign(a - PLANT_DEADBAND_PWM, pwm) / (255.0 - PLANT_DEADBAND_PWM);
}
static double motor_pwm(int k) {
  double duty = avr->data[kOcrAddr[k]];
  return (avr->data[ADDR_PORTA] & (1u << k)) ? duty : -duty;
}

static avr_irq_t *g_adc[8], *g_enc_a[4], *g_enc_b[4];

static void set_mv(int ch, double mv) {
  if (mv < 0) mv = 0;
  if (mv > 5000) mv = 5000;
  /* simavr converts with (mV * 1023) / Vref, the AVR with Vin * 1024 / Vref: scale so the
   * firmware sees what the real ADC would give. */
  mv = mv * 1024.0 / 1023.0;
  avr_raise_irq(g_adc[ch], (uint32_t)(mv + 0.5));
}

static avr_cycle_count_t plant_step(avr_t *a, avr_cycle_count_t when, void *param) {
  (void)param;
  const double dt = PLANT_DT_US * 1e-6;
  for (int f = 0; f < 2; f++) {
    array_t *ar = &g_arr[f];
    for (int s = 0; s < 2; s++) {
      double gain = s == 0 ? 1.0 : PLANT_SIDE1_GAIN;
      double target = PLANT_SCREW_VMAX_MM_S * gain * effective(motor_pwm(f * 2 + s));
      if (target > 0.0) target *= 1.0 - PLANT_PULL_FACTOR * exp(-ar->gap[s] / PLANT_PULL_LENGTH_MM);
      if (ar->stalled) {
        target = 0.0;
        ar->vel[s] = 0.0;
      }
      double k = dt / PLANT_MOTOR_TAU_S;
      ar->vel[s] += (target - ar->vel[s]) * (k < 1.0 ? k : 1.0);
      double g = ar->gap[s] + ar->vel[s] * dt;
      if (g <= 0.0 || g >= PLANT_GAP_MAX_MM) {
        g = g < 0.0 ? 0.0 : (g > PLANT_GAP_MAX_MM ? PLANT_GAP_MAX_MM : g);
        ar->vel[s] = 0.0;
      }
      ar->gap[s] = g;
      double mv = ar->on_surface ? ARA_DIST_MV_AT_0 + g * ARA_DIST_UV_PER_UM + gauss() * PLANT_SENSOR_NOISE_MV
                                 : ARA_DIST_OOR_MV + 50.0;
      set_mv(f * 2 + s, mv);
    }
  }
  double left = 0, right = 0;
  for (int w = 0; w < 4; w++) {
    wheel_t *wh = &g_wheel[w];
    double target = PLANT_WHEEL_WMAX_RAD_S * effective(motor_pwm(4 + w));
    double k = dt / PLANT_WHEEL_TAU_S;
    wh->omega += (target - wh->omega) * (k < 1.0 ? k : 1.0);
    wh->angle += wh->omega * dt;
    long c = (long)floor(wh->angle * ARA_ENCODER_CPR / (2.0 * M_PI));
    while (wh->counts != c) {
      /* One A rising edge per count; B's level at that edge gives the direction. */
      int up = c > wh->counts;
      avr_raise_irq(g_enc_b[w], up ? 1 : 0);
      avr_raise_irq(g_enc_a[w], 1);
      avr_raise_irq(g_enc_a[w], 0);
      wh->counts += up ? 1 : -1;
    }
    if (w % 2 == 0) left += 0.5 * wh->omega; else right += 0.5 * wh->omega;
  }
  double yaw = PLANT_WHEEL_RADIUS_M * (right - left) / PLANT_TRACK_M;
  set_mv(ADC_GYRO, ARA_GYRO_MV_AT_0 + yaw * 1e6 / ARA_GYRO_URAD_S_PER_MV);
  set_mv(5, ARA_ACC_MV_AT_0);
  set_mv(6, ARA_ACC_MV_AT_0);
  set_mv(7, ARA_ACC_MV_AT_0 + PLANT_GRAVITY_M_S2 * 1e6 / ARA_ACC_UM_S2_PER_MV);
  if (g_trace && (g_steps % 10) == 0)
    fprintf(g_trace, "%.4f %.5f %.5f %.5f %.5f %d %d\n", (double)when / a->frequency,
            0.5 * (g_arr[0].gap[0] + g_arr[0].gap[1]), 0.5 * (g_arr[1].gap[0] + g_arr[1].gap[1]),
            g_arr[0].gap[0], g_arr[0].gap[1], (int)motor_pwm(0), (int)motor_pwm(1));
  g_steps++;
  return when + avr_usec_to_cycles(a, PLANT_DT_US);
}


/* ---- UART <-> pty ------------------------------------------------------------------------- */
static int g_master = -1, g_slave = -1;
static char g_slave_name[128];
static const char *g_link;
static uint8_t g_rxq[4096];
static size_t g_rxq_head, g_rxq_len;
static uint8_t g_txq[8192];
static size_t g_txq_len;
static int g_xon = 1;
static avr_irq_t *g_uart_in;
static uint64_t g_reopen_at_ns;

static uint64_t now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static void pump_rx(void) {
  while (g_xon && g_rxq_len) {
    uint8_t b = g_rxq[g_rxq_head];
    g_rxq_head = (g_rxq_head + 1) % sizeof(g_rxq);
    g_rxq_len--;
    avr_raise_irq(g_uart_in, b);
  }
}
static void uart_out_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)param;
  if (g_master < 0) return; /* link down: the bytes go nowhere, as on an unplugged cable */
  if (g_txq_len < sizeof(g_txq)) g_txq[g_txq_len++] = (uint8_t)value;
}
static void xon_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)value;
  (void)param;
  g_xon = 1;
  pump_rx();
}
static void xoff_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)value;
  (void)param;
  g_xon = 0;
}

static int open_link(void) {
  struct termios t;
  if (openpty(&g_master, &g_slave, g_slave_name, NULL, NULL) < 0) {
    perror("openpty");
    return -1;
  }
  tcgetattr(g_slave, &t);
  cfmakeraw(&t);
  tcsetattr(g_slave, TCSANOW, &t);
  fcntl(g_master, F_SETFL, fcntl(g_master, F_GETFL) | O_NONBLOCK);
  if (g_link) {
    char tmp[4096];
    snprintf(tmp, sizeof(tmp), "%s.tmp%d", g_link, (int)getpid());
    unlink(tmp);
    if (symlink(g_slave_name, tmp) < 0 || rename(tmp, g_link) < 0) {
      perror("link");
      return -1;
    }
  }
  printf("READY %s\n", g_slave_name);
  fflush(stdout);
  return 0;
}
static void close_link(void) {
  if (g_link) {
    char cur[256];
    ssize_t n = readlink(g_link, cur, sizeof(cur) - 1);
    if (n > 0) {
      cur[n] = 0;
      if (strcmp(cur, g_slave_name) == 0) unlink(g_link);
    }
  }
  if (g_master >= 0) close(g_master);
  if (g_slave >= 0) close(g_slave);
  g_master = g_slave = -1;
  g_rxq_len = 0;
  g_txq_len = 0;
}

static void io_poll(void) {
  if (g_master >= 0) {
    uint8_t buf[512];
    while (g_rxq_len < sizeof(g_rxq) - sizeof(buf)) {
      ssize_t n = read(g_master, buf, sizeof(buf));
      if (n <= 0) break;
      for (ssize_t i = 0; i < n; i++) g_rxq[(g_rxq_head + g_rxq_len++) % sizeof(g_rxq)] = buf[i];
    }
    pump_rx();
    if (g_txq_len) {
      ssize_t n = write(g_master, g_txq, g_txq_len);
      if (n > 0) {
        memmove(g_txq, g_txq + n, g_txq_len - (size_t)n);
        g_txq_len -= (size_t)n;
      } else if (n < 0 && errno != EAGAIN) {
        g_txq_len = 0;
      }
      if (g_txq_len > sizeof(g_txq) / 2) g_txq_len = 0; /* nobody reads: drop, like a UART overrun */
    }
  } else if (g_reopen_at_ns && now_ns() >= g_reopen_at_ns) {
    g_reopen_at_ns = 0;
    open_link();
  }
}

static void handle_command(char *line) {
  int a = 0, b = 0;
  if (line[0] == 0) return;
  if (sscanf(line, "surface %d %d", &a, &b) == 2 && a >= 0 && a < 2) {
    g_arr[a].on_surface = b != 0;
  } else if (sscanf(line, "stall %d %d", &a, &b) == 2 && a >= 0 && a < 2) {
    g_arr[a].stalled = b != 0;
  } else if (sscanf(line, "drop %d", &a) == 1) {
    close_link();
    g_reopen_at_ns = now_ns() + (uint64_t)a * 1000000ull;
    if (!g_reopen_at_ns) g_reopen_at_ns = 1;
  } else if (strncmp(line, "quit", 4) == 0) {
    g_quit = 1;
  } else {
    fprintf(stderr, "ara_sim: unknown command: %s\n", line);
  }
}

static void stdin_poll(void) {
  static char line[256];
  static size_t n;
  char c;
  for (;;) {
    ssize_t r = read(0, &c, 1);
    if (r == 0) { /* stdin closed: our parent is gone */
      g_quit = 1;
      return;
    }
    if (r < 0) return;
    if (c == '\n' || n == sizeof(line) - 1) {
      line[n] = 0;
      n = 0;
      handle_command(line);
    } else {
      line[n++] = c;
    }
  }
}

static void no_sleep(avr_t *a, avr_cycle_count_t how_long) {
  /* The main loop keeps simulated time on wall-clock time; simavr's default would usleep for
   * every short idle stretch. */
  (void)a;
  (void)how_long;
}

static void on_signal(int sig) {
  (void)sig;
  g_quit = 1;
}

int main(int argc, char **argv) {
  const char *elf = NULL, *trace = NULL;
  unsigned long seed = 0;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--link") && i + 1 < argc) g_link = argv[++i];
    else if (!strcmp(argv[i], "--seed") && i + 1 < argc) seed = strtoul(argv[++i], NULL, 0);
    else if (!strcmp(argv[i], "--trace") && i + 1 < argc) trace = argv[++i];
    else if (argv[i][0] != '-') elf = argv[i];
    else {
      fprintf(stderr, "usage: ara_sim [--link PATH] [--seed N] [--trace FILE] FIRMWARE.elf\n");
      return 2;
    }
  }
  if (!elf) {
    fprintf(stderr, "usage: ara_sim [--link PATH] [--seed N] [--trace FILE] FIRMWARE.elf\n");
    return 2;
  }
  g_rng ^= (seed + 1) * 0xBF58476D1CE4E5B9ull;
  elf_firmware_t fw;
  memset(&fw, 0, sizeof(fw));
  if (elf_read_firmware(elf, &fw) != 0) {
    fprintf(stderr, "ara_sim: cannot read %s\n", elf);
    return 1;
  }
  avr = avr_make_mcu_by_name("atmega2560");
  if (!avr) {
    fprintf(stderr, "ara_sim: no atmega2560 core in this simavr\n");
    return 1;
  }
  avr_init(avr);
  avr_load_firmware(avr, &fw);
  avr->frequency = 16000000;
  avr->vcc = avr->avcc = avr->aref = 5000;
  avr->sleep = no_sleep;
  avr->log = LOG_ERROR;

  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_STDIO;
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  g_uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out_hook, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), xon_hook, NULL);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), xoff_hook, NULL);
  for (int ch = 0; ch < 8; ch++) g_adc[ch] = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + ch);
  for (int w = 0; w < 4; w++) {
    g_enc_a[w] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), w);
    g_enc_b[w] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('C'), w);
  }
  for (int f = 0; f < 2; f++) {
    g_arr[f].gap[0] = g_arr[f].gap[1] = PLANT_INITIAL_GAP_MM;
    g_arr[f].on_surface = 1;
  }
  if (trace && !(g_trace = fopen(trace, "w"))) {
    perror(trace);
    return 1;
  }
  avr_cycle_timer_register_usec(avr, PLANT_DT_US, plant_step, NULL);
  /* Set the sensor voltages once before the firmware's first conversion. */
  plant_step(avr, 0, NULL);

  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  signal(SIGPIPE, SIG_IGN);
  fcntl(0, F_SETFL, fcntl(0, F_GETFL) | O_NONBLOCK);
  if (open_link() < 0) return 1;

  const uint64_t t0 = now_ns();
  const avr_cycle_count_t batch = 8000; /* 0.5 ms of simulated time between I/O polls */
  avr_cycle_count_t next_io = avr->cycle + batch;
  int rc = 0;
  while (!g_quit) {
    int st = avr_run(avr);
    if (st == cpu_Done || st == cpu_Crashed) {
      fprintf(stderr, "ara_sim: firmware %s at cycle %llu\n", st == cpu_Done ? "stopped" : "crashed",
              (unsigned long long)avr->cycle);
      rc = 1;
      break;
    }
    if (avr->cycle < next_io) continue;
    next_io = avr->cycle + batch;
    io_poll();
    stdin_poll();
    uint64_t sim_ns = (uint64_t)avr->cycle * 125ull / 2ull; /* 62.5 ns per cycle at 16 MHz */
    uint64_t wall_ns = now_ns() - t0;
    if (sim_ns > wall_ns + 200000ull) {
      struct timespec ts = {0, (long)(sim_ns - wall_ns)};
      if (ts.tv_nsec >= 1000000000L) {
        ts.tv_sec = ts.tv_nsec / 1000000000L;
        ts.tv_nsec %= 1000000000L;
      }
      nanosleep(&ts, NULL);
    }
  }
  close_link();
  if (g_trace) fclose(g_trace);
  return rc;
}
