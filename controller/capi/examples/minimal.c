#include <math.h>
#include <stdio.h>
#include "confmap_controller.h"

int main(void) {
  cd_config cfg = {{{57.3, 114.6, 2000.0}, {57.3, 114.6, 2000.0}}, /* deg/s, deg/s², deg/s³ */
                   {1.0, 1.0}, {-10.0, 60.0}, 0.0, 0.001, 1};       /* barriers, limits, lag, dt, guard */
  cd_obstacle wall = {{20.0, 25.0}, {-10.0, 30.0}, CD_HANG_LOWER, -INFINITY};
  static cd_state s; /* caller-owned, no heap */
  double cmd[2] = {40.0, 0.0}, pos[2] = {0.0, 10.0}, vel[2] = {0.0, 0.0}, out[2];
  int k, hit = 0, st = cd_init(&s, &cfg, &wall, 1);
  for (k = 0; st == CD_OK && k < 3000; k++) {  /* 3 s at 1 kHz, the operator drives at the wall */
    st = cd_step(&s, cmd, pos, out);             /* out: speed references for the two drives */
    if (st == CD_OK) st = cd_plant_step(&cfg, pos, vel, out); /* here the drives are simulated */
    hit |= pos[0] >= 20.0 && pos[0] <= 25.0 && pos[1] <= 30.0;
  }
  printf("status %d, entered the wall %d, at traverse %.2f elevation %.2f\n", st, hit, pos[0], pos[1]);
  return st != CD_OK || hit;
}
