/* The closed loop of `confmap drive` (src/damp/sim.rs) through the C library: the command
 * (a per-step table, or the position loop toward timed targets) -> cd_step -> the plant model,
 * one row per control step. tests/controller_c.rs feeds scenarios on stdin and compares the
 * rows with the simulator's, bit for bit.
 *
 * Input, native doubles and int64 per scenario:
 *   kind (0: end, 1: command table, 2: position targets), full (1: print every row),
 *   config [13]: velocity, acceleration, jerk (traverse), the same (elevation), barrier [2],
 *     elevation_range [2], plant_lag, dt, guard,
 *   start [2], n_steps, n_obstacles, then per obstacle [6]: t0, t1, e0, e1, hang, active_from,
 *   kind 1: n_steps x [2] commands; kind 2: n_targets, then n_targets x [3]: t, traverse, elevation.
 * Output per scenario: the rows (if full) as "%.17g" CSV like `drive -o`, then
 *   "end <status> <digest> <collided> <steps>", the digest an FNV-1a-style hash of the bits
 *   of every row value, `collided` the invariant of contract section 5 checked here again.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "confmap_controller.h"

#define MAX_OBS CD_MAX_OBSTACLES

static int read_f64(double *v, size_t n) { return fread(v, sizeof(double), n, stdin) == n; }

static int read_i64(int64_t *v) { return fread(v, sizeof(int64_t), 1, stdin) == 1; }

static void fail(const char *what) {
  fprintf(stderr, "drive.c: %s\n", what);
  exit(2);
}

static uint64_t mix(uint64_t h, double v) {
  uint64_t b;
  memcpy(&b, &v, sizeof b);
  return (h ^ b) * UINT64_C(0x100000001b3);
}

/* Algorithm 4.2, as src/damp collision_det. */
static int inside(const double p[2], const cd_obstacle *o) {
  int in_t = (p[0] <= o->traverse[1] && p[0] >= o->traverse[0]) ||
             (p[0] + 360.0 <= o->traverse[1] && p[0] + 360.0 >= o->traverse[0]);
  return in_t && p[1] <= o->elevation[1] && p[1] >= o->elevation[0];
}

/* sim.rs mark_trapped: obstacles that appear around the turret do not count until it leaves. */
static void mark(const cd_obstacle *obs, int64_t n, const double p[2], double t, int *was,
                 int *trapped) {
  int64_t i;
  for (i = 0; i < n; i++) {
    if (t >= obs[i].active_from && !was[i]) {
      was[i] = 1;
      if (inside(p, &obs[i])) trapped[i] = 1;
    }
  }
}

static int run_one(int64_t kind) {
  int64_t full;
  double c[13], start[2], *table = NULL, *targets = NULL;
  int64_t n_steps, n_obs, n_targets = 0, i, k = 0, next_target = 0;
  cd_config cfg;
  cd_obstacle obs[MAX_OBS];
  int was[MAX_OBS] = {0}, trapped[MAX_OBS] = {0}, collided = 0;
  static cd_state state;
  cd_position_loop pl;
  double pos[2], vel[2] = {0.0, 0.0};
  uint64_t h = UINT64_C(0xcbf29ce484222325);
  int32_t st;

  if (!read_i64(&full) || !read_f64(c, 13) || !read_f64(start, 2) || !read_i64(&n_steps) ||
      !read_i64(&n_obs))
    fail("truncated scenario header");
  if (n_obs < 0 || n_obs > MAX_OBS || n_steps < 0) fail("bad counts");
  for (i = 0; i < n_obs; i++) {
    double o[6];
    if (!read_f64(o, 6)) fail("truncated obstacle");
    obs[i].traverse[0] = o[0];
    obs[i].traverse[1] = o[1];
    obs[i].elevation[0] = o[2];
    obs[i].elevation[1] = o[3];
    obs[i].hang = (int32_t)o[4];
    obs[i].active_from = o[5];
  }
  if (kind == 1) {
    table = malloc(sizeof(double) * 2 * (size_t)(n_steps ? n_steps : 1));
    if (!table || !read_f64(table, 2 * (size_t)n_steps)) fail("truncated command table");
  } else {
    if (!read_i64(&n_targets) || n_targets < 0) fail("bad target count");
    targets = malloc(sizeof(double) * 3 * (size_t)(n_targets ? n_targets : 1));
    if (!targets || !read_f64(targets, 3 * (size_t)n_targets)) fail("truncated targets");
  }
  for (i = 0; i < 2; i++) {
    cfg.limits[i].velocity = c[3 * i];
    cfg.limits[i].acceleration = c[3 * i + 1];
    cfg.limits[i].jerk = c[3 * i + 2];
    cfg.barrier[i] = c[6 + i];
    cfg.elevation_range[i] = c[8 + i];
  }
  cfg.plant_lag = c[10];
  cfg.dt = c[11];
  cfg.guard = (int32_t)c[12];
  memset(&pl, 0, sizeof pl);
  pos[0] = start[0];
  pos[1] = start[1];

  st = cd_init(&state, &cfg, obs, (size_t)n_obs);
  mark(obs, n_obs, pos, 0.0, was, trapped);
  for (k = 0; st == CD_OK && k < n_steps; k++) {
    double t = (double)k * cfg.dt, t1 = (double)(k + 1) * cfg.dt;
    double cmd[2] = {0.0, 0.0}, w[2], v0[2], acc[2], row[9];
    int hit;
    if (kind == 1) {
      cmd[0] = table[2 * k];
      cmd[1] = table[2 * k + 1];
    } else {
      while (next_target < n_targets && targets[3 * next_target] <= t) next_target++;
      if (next_target > 0) {
        st = cd_position_command(&pl, &cfg, &targets[3 * (next_target - 1) + 1], pos, cmd);
        if (st != CD_OK) break;
      }
    }
    st = cd_step(&state, cmd, pos, w);
    if (st != CD_OK) break;
    v0[0] = vel[0];
    v0[1] = vel[1];
    st = cd_plant_step(&cfg, pos, vel, w);
    if (st != CD_OK) break;
    acc[0] = (vel[0] - v0[0]) / cfg.dt;
    acc[1] = (vel[1] - v0[1]) / cfg.dt;
    /* sim.rs hits: beyond an elevation limit, or inside an active obstacle not trapped in */
    mark(obs, n_obs, pos, t1, was, trapped);
    hit = pos[1] < cfg.elevation_range[0] || pos[1] > cfg.elevation_range[1];
    for (i = 0; i < n_obs; i++) {
      int in;
      if (t1 < obs[i].active_from) continue;
      in = inside(pos, &obs[i]);
      if (trapped[i] && !in) trapped[i] = 0;
      hit |= in && !trapped[i];
    }
    collided |= hit;
    row[0] = t1;
    row[1] = cmd[0];
    row[2] = cmd[1];
    row[3] = vel[0];
    row[4] = vel[1];
    row[5] = acc[0];
    row[6] = acc[1];
    row[7] = pos[0];
    row[8] = pos[1];
    for (i = 0; i < 9; i++) h = mix(h, row[i]);
    if (full)
      printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", row[0], row[1], row[2],
             row[3], row[4], row[5], row[6], row[7], row[8]);
  }
  printf("end %d %016" PRIx64 " %d %" PRId64 "\n", (int)st, h, collided, k);
  fflush(stdout); /* the reader waits for this line before it sends more */
  free(table);
  free(targets);
  return st;
}

int main(void) {
  int64_t kind;
  while (read_i64(&kind) && kind != 0) {
    if (kind != 1 && kind != 2) fail("bad scenario kind");
    run_one(kind);
  }
  return 0;
}
