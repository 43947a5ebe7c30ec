/* Bad input to every function of the C library gives its status code, never an abort, and
 * leaves the outputs as they were. Exit 0 when every check holds; prints the failed ones. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "confmap_controller.h"

static int failures = 0;

static void expect(int got, int want, const char *what) {
  if (got != want) {
    printf("FAIL %s: status %d, expected %d\n", what, got, want);
    failures++;
  }
}

int main(void) {
  cd_config good = {{{57.3, 114.6, 2000.0}, {57.3, 114.6, 2000.0}}, {1.0, 1.0}, {-10.0, 60.0},
                    0.0, 0.001, 1};
  cd_config bad;
  cd_obstacle o = {{20.0, 25.0}, {-10.0, 30.0}, CD_HANG_LOWER, -INFINITY};
  cd_obstacle many[CD_MAX_OBSTACLES + 1], badobs;
  static cd_state s, fresh;
  cd_position_loop pl;
  double cmd[2] = {10.0, 0.0}, pos[2] = {0.0, 10.0}, vel[2] = {0.0, 0.0};
  double out[2] = {123.0, 456.0}, nan_pair[2], inf_pair[2], target[2] = {90.0, 20.0};
  uint64_t n_c = 0;
  int i;

  nan_pair[0] = 0.0;
  nan_pair[1] = NAN;
  inf_pair[0] = INFINITY;
  inf_pair[1] = 0.0;
  for (i = 0; i < CD_MAX_OBSTACLES + 1; i++) many[i] = o;

  expect(cd_step(&fresh, cmd, pos, out), CD_NOT_INITIALIZED, "step before init");
  expect(cd_init(NULL, &good, &o, 1), CD_NULL_POINTER, "init NULL state");
  expect(cd_init(&s, NULL, &o, 1), CD_NULL_POINTER, "init NULL config");
  expect(cd_init(&s, &good, NULL, 1), CD_NULL_POINTER, "init NULL obstacles");
  expect(cd_init(&s, &good, many, CD_MAX_OBSTACLES + 1), CD_TOO_MANY_OBSTACLES, "too many");
  expect(cd_init(&s, &good, many, (size_t)-1), CD_TOO_MANY_OBSTACLES, "SIZE_MAX obstacles");

  bad = good;
  bad.dt = NAN;
  expect(cd_init(&s, &bad, &o, 1), CD_BAD_CONFIG, "NaN dt");
  bad = good;
  bad.limits[1].jerk = -1.0;
  expect(cd_init(&s, &bad, &o, 1), CD_BAD_CONFIG, "negative jerk");
  bad = good;
  bad.elevation_range[0] = 70.0;
  expect(cd_init(&s, &bad, &o, 1), CD_BAD_CONFIG, "inverted elevation range");
  bad = good;
  bad.guard = 7;
  expect(cd_init(&s, &bad, &o, 1), CD_BAD_CONFIG, "guard not 0/1");
  bad = good;
  bad.plant_lag = INFINITY;
  expect(cd_init(&s, &bad, &o, 1), CD_BAD_CONFIG, "infinite lag");
  expect(cd_step(&s, cmd, pos, out), CD_NOT_INITIALIZED, "step after failed init");

  badobs = o;
  badobs.traverse[0] = NAN;
  expect(cd_init(&s, &good, &badobs, 1), CD_BAD_OBSTACLE, "NaN obstacle");
  badobs = o;
  badobs.elevation[0] = 40.0;
  expect(cd_init(&s, &good, &badobs, 1), CD_BAD_OBSTACLE, "inverted obstacle");
  badobs = o;
  badobs.hang = 2;
  expect(cd_init(&s, &good, &badobs, 1), CD_BAD_OBSTACLE, "hang 2");
  badobs = o;
  badobs.active_from = NAN;
  expect(cd_init(&s, &good, &badobs, 1), CD_BAD_OBSTACLE, "NaN active_from");
  badobs = o;
  badobs.traverse[0] = 20.0;
  badobs.traverse[1] = 20.0 + 1e-12;
  expect(cd_init(&s, &good, &badobs, 1), CD_NC_TOO_LARGE, "n_c beyond 2^40");

  expect(cd_init(&s, &good, NULL, 0), CD_OK, "no obstacles");
  expect(cd_init(&s, &good, &o, 1), CD_OK, "init");
  expect(cd_equivalent_count(&s, &n_c), CD_OK, "n_c");
  if (n_c < 1) {
    printf("FAIL n_c = %llu\n", (unsigned long long)n_c);
    failures++;
  }
  expect(cd_step(&s, nan_pair, pos, out), CD_NON_FINITE, "NaN command");
  expect(cd_step(&s, cmd, inf_pair, out), CD_NON_FINITE, "infinite position");
  expect(cd_step(&s, NULL, pos, out), CD_NULL_POINTER, "NULL command");
  expect(cd_step(&s, cmd, pos, NULL), CD_NULL_POINTER, "NULL out");
  if (out[0] != 123.0 || out[1] != 456.0) {
    printf("FAIL out changed by refused steps\n");
    failures++;
  }
  expect(cd_set_obstacles(&s, &badobs, 1), CD_NC_TOO_LARGE, "regroup too narrow");
  expect(cd_set_obstacles(&s, many, CD_MAX_OBSTACLES + 1), CD_TOO_MANY_OBSTACLES, "regroup many");
  expect(cd_step(&s, cmd, pos, out), CD_OK, "step after refused regroups");
  expect(cd_plant_step(&good, pos, vel, nan_pair), CD_NON_FINITE, "plant NaN speed");
  expect(cd_plant_step(&bad, pos, vel, out), CD_BAD_CONFIG, "plant bad config");
  memset(&pl, 0, sizeof pl);
  expect(cd_position_command(&pl, &good, nan_pair, pos, out), CD_NON_FINITE, "target NaN");
  expect(cd_position_command(&pl, &good, target, pos, out), CD_OK, "position command");
  if (!(out[0] > 0.0) || pl.has_target != 1) {
    printf("FAIL position loop: %g, has_target %d\n", out[0], pl.has_target);
    failures++;
  }
  printf("%d failures\n", failures);
  return failures != 0;
}
