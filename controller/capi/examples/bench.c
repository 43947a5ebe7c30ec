/* Step time of the C library on the workload of `confmap bench` (src/damp/bench.rs): four 5°
 * obstacles, n_o = 6, n_c = 4, thesis limits, 1 kHz, full traverse speed with the elevation
 * sweeping ±30 °/s every 2 s, ideal plant; 10^6 steps. Prints the mean and the slowest step.
 *   cc -std=c99 -O2 -I controller/capi/include controller/capi/examples/bench.c \
 *      target/controller/libconfmap_controller.a -lm -o bench && ./bench          */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <time.h>

#include "confmap_controller.h"

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(void) {
  cd_config cfg = {{{57.3, 114.6, 2000.0}, {57.3, 114.6, 2000.0}}, {1.0, 1.0}, {-20.0, 60.0},
                   0.0, 0.001, 1};
  cd_obstacle obs[4] = {{{-120.0, -115.0}, {-20.0, 10.0}, CD_HANG_LOWER, -INFINITY},
                        {{-30.0, -25.0}, {-20.0, 0.0}, CD_HANG_LOWER, -INFINITY},
                        {{60.0, 65.0}, {40.0, 60.0}, CD_HANG_UPPER, -INFINITY},
                        {{150.0, 155.0}, {35.0, 60.0}, CD_HANG_UPPER, -INFINITY}};
  static cd_state s;
  double pos[2] = {-170.0, 20.0}, vel[2] = {0.0, 0.0}, out[2], slowest = 0.0, t0, total;
  long k, steps = 1000000, over_1us = 0, over_10us = 0, over_100us = 0;
  int st = cd_init(&s, &cfg, obs, 4);
  t0 = now();
  for (k = 0; st == CD_OK && k < steps; k++) {
    double cmd[2], a = now(), b;
    cmd[0] = 57.3;
    cmd[1] = (k / 2000) % 2 == 0 ? 30.0 : -30.0;
    st = cd_step(&s, cmd, pos, out);
    b = now();
    if (b - a > slowest) slowest = b - a;
    over_1us += b - a > 1e-6;
    over_10us += b - a > 1e-5;
    over_100us += b - a > 1e-4;
    if (st == CD_OK) st = cd_plant_step(&cfg, pos, vel, out);
  }
  total = now() - t0;
  printf("status %d: %ld steps, mean %.0f ns a step (cd_step + plant + 2 clock reads), "
         "slowest cd_step %.0f ns; cd_step over 1 us: %ld, over 10 us: %ld, over 100 us: %ld; "
         "state %u bytes\n",
         st, k, 1e9 * total / (double)k, 1e9 * slowest, over_1us, over_10us, over_100us,
         (unsigned)sizeof s);
  return st;
}
