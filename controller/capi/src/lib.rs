//! The C ABI of the End Damping controller (`confmap-controller`): a static library and the
//! header `include/confmap_controller.h` (written by cbindgen; `tests/controller_c.rs` checks
//! the committed one is current).
//!
//! Every function returns a status code (`CD_OK` = 0) and never aborts: pointers are checked for
//! NULL, counts against the capacity, numbers by the core (NaN or infinite inputs are refused),
//! and the core has no reachable panic. The state is caller-allocated storage (`cd_state`, a
//! fixed size, no heap); `cd_init` fills it, the other calls refuse a state it did not fill.
//!
//! Built with `cargo build --profile controller -p confmap-controller-c` (panic = "abort") the
//! library is `no_std` and needs nothing but the C runtime's `memcpy`/`memset`; `core` on
//! stable cannot unwind without `std`, so under an unwinding profile (`cargo build
//! --workspace`) it links `std` instead and is otherwise the same.

#![cfg_attr(panic = "abort", no_std)]
#![allow(non_camel_case_types)]

use core::mem::{align_of, size_of};

use confmap_controller::end_damping::Config;
use confmap_controller::position_loop::PositionLoop;
use confmap_controller::{AxisLimits, Controller, Hang, Obstacle, Plant, PlantState, Rect, Status};

/// Most user obstacles a `cd_state` holds (the two elevation limits come on top).
pub const CD_MAX_OBSTACLES: usize = 30;
/// Size of `cd_state.storage` in 64-bit words: the core state of 32 obstacle slots (3360 bytes
/// on a 64-bit target; a compile-time check keeps it large enough).
pub const CD_STATE_WORDS: usize = 420;
/// `cd_state.magic` after a successful `cd_init`.
pub const CD_MAGIC: u64 = 0x4344_5354_4154_4531;

/// Success.
pub const CD_OK: i32 = 0;
/// A command, measured position or speed is NaN or infinite.
pub const CD_NON_FINITE: i32 = 1;
/// A limit, barrier, elevation range, lag or period is NaN, infinite, or out of range.
pub const CD_BAD_CONFIG: i32 = 2;
/// An obstacle is NaN, infinite or inverted, its hang is not 0/1, or active_from is NaN.
pub const CD_BAD_OBSTACLE: i32 = 3;
/// More than `CD_MAX_OBSTACLES` obstacles.
pub const CD_TOO_MANY_OBSTACLES: i32 = 4;
/// n_c of thesis Eq. 4.7 is too large (narrow obstacles against long look-ahead distances).
pub const CD_NC_TOO_LARGE: i32 = 5;
/// A pointer argument is NULL.
pub const CD_NULL_POINTER: i32 = 6;
/// The state was not filled by a successful `cd_init`.
pub const CD_NOT_INITIALIZED: i32 = 7;

/// The obstacle hangs from the lower elevation limit (avoided by rising).
pub const CD_HANG_LOWER: i32 = 0;
/// The obstacle hangs from the upper elevation limit (avoided by depressing).
pub const CD_HANG_UPPER: i32 = 1;

const CAP: usize = CD_MAX_OBSTACLES + 2;
type Core = Controller<CAP>;

// the storage holds the core state, aligned
const _: () = assert!(size_of::<Core>() <= CD_STATE_WORDS * 8);
const _: () = assert!(align_of::<Core>() <= align_of::<u64>());

/// Kinematic limits of one axis (deg/s, deg/s², deg/s³), the same for both signs.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct cd_axis_limits {
    pub velocity: f64,
    pub acceleration: f64,
    pub jerk: f64,
}

/// Fixed parameters of a controller. Index 0 is the traverse axis, 1 the elevation axis.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct cd_config {
    pub limits: [cd_axis_limits; 2],
    /// Virtual barriers δ_t, δ_e [deg] (thesis Fig. 4.6).
    pub barrier: [f64; 2],
    /// Lower and upper elevation limits [deg].
    pub elevation_range: [f64; 2],
    /// First-order lag of the closed speed loops [s] (0 = ideal), which the guard predicts.
    pub plant_lag: f64,
    /// Control period [s].
    pub dt: f64,
    /// 1: the braking guard and the shaper's terminal settle (as `confmap drive`); 0: thesis
    /// Algorithm 4.1 as written.
    pub guard: i32,
}

/// An obstacle: the closed rectangle traverse × elevation [deg], traverse within [−180, 180].
#[repr(C)]
#[derive(Clone, Copy)]
pub struct cd_obstacle {
    pub traverse: [f64; 2],
    pub elevation: [f64; 2],
    /// `CD_HANG_LOWER` or `CD_HANG_UPPER`.
    pub hang: i32,
    /// Active from this time on [s] (`-INFINITY`: always).
    pub active_from: f64,
}

/// Caller-allocated controller state (static or on the stack; no heap). Opaque.
#[repr(C)]
pub struct cd_state {
    pub magic: u64,
    pub storage: [u64; CD_STATE_WORDS],
}

/// State of the position loop in front of End Damping (thesis §4.2.4). Zero it to start.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct cd_position_loop {
    pub target: [f64; 2],
    /// +1 counter-clockwise, −1 clockwise: chosen when the target changes.
    pub dir: f64,
    /// 0 until the first target.
    pub has_target: i32,
}

fn code(s: Status) -> i32 {
    match s {
        Status::NonFinite => CD_NON_FINITE,
        Status::BadConfig => CD_BAD_CONFIG,
        Status::BadObstacle => CD_BAD_OBSTACLE,
        Status::TooManyObstacles => CD_TOO_MANY_OBSTACLES,
        Status::NcTooLarge => CD_NC_TOO_LARGE,
    }
}

fn limits(c: &cd_config) -> [AxisLimits; 2] {
    c.limits.map(|l| AxisLimits {
        velocity: l.velocity,
        acceleration: l.acceleration,
        jerk: l.jerk,
    })
}

fn config(c: &cd_config) -> Result<Config, i32> {
    if c.guard != 0 && c.guard != 1 {
        return Err(CD_BAD_CONFIG);
    }
    Ok(Config {
        limits: limits(c),
        barrier: c.barrier,
        elevation_range: c.elevation_range,
        plant: Plant::new(c.plant_lag, c.dt),
        guard: c.guard == 1,
    })
}

/// The obstacles as the core's, in a fixed-size buffer; `n` is checked before the slice is made.
unsafe fn obstacles(
    p: *const cd_obstacle,
    n: usize,
    buf: &mut [Obstacle; CD_MAX_OBSTACLES],
) -> Result<&[Obstacle], i32> {
    if n > CD_MAX_OBSTACLES {
        return Err(CD_TOO_MANY_OBSTACLES);
    }
    if n == 0 {
        return Ok(&buf[..0]);
    }
    if p.is_null() {
        return Err(CD_NULL_POINTER);
    }
    let src = core::slice::from_raw_parts(p, n);
    for (b, o) in buf.iter_mut().zip(src) {
        let hang = match o.hang {
            CD_HANG_LOWER => Hang::Lower,
            CD_HANG_UPPER => Hang::Upper,
            _ => return Err(CD_BAD_OBSTACLE),
        };
        let rect = Rect {
            t: o.traverse,
            e: o.elevation,
        };
        *b = Obstacle::new(rect, hang, o.active_from);
    }
    Ok(&buf[..n])
}

unsafe fn core_mut<'a>(state: *mut cd_state) -> Result<&'a mut Core, i32> {
    if state.is_null() {
        return Err(CD_NULL_POINTER);
    }
    if (*state).magic != CD_MAGIC {
        return Err(CD_NOT_INITIALIZED);
    }
    Ok(&mut *((*state).storage.as_mut_ptr() as *mut Core))
}

unsafe fn pair(p: *const f64) -> Result<[f64; 2], i32> {
    if p.is_null() {
        return Err(CD_NULL_POINTER);
    }
    Ok([*p, *p.add(1)])
}

unsafe fn put(out: *mut f64, v: [f64; 2]) {
    *out = v[0];
    *out.add(1) = v[1];
}

fn status(r: Result<(), i32>) -> i32 {
    match r {
        Ok(()) => CD_OK,
        Err(c) => c,
    }
}

/// Fill `state` with a controller at rest at time 0 for `config` and the `n` obstacles
/// (without the elevation limits: they are added). On an error the state is left
/// uninitialized (`magic` = 0).
///
/// # Safety
/// `state` and `config` point to valid objects (or are NULL); `obstacles` points to `n`
/// obstacles (or is NULL when `n` = 0).
#[no_mangle]
pub unsafe extern "C" fn cd_init(
    state: *mut cd_state,
    config: *const cd_config,
    obstacles: *const cd_obstacle,
    n: usize,
) -> i32 {
    status((|| {
        if state.is_null() || config.is_null() {
            return Err(CD_NULL_POINTER);
        }
        (*state).magic = 0;
        let cfg = self::config(&*config)?;
        let mut buf = [Obstacle::EMPTY; CD_MAX_OBSTACLES];
        let obs = self::obstacles(obstacles, n, &mut buf)?;
        let c = Core::new(cfg, obs).map_err(code)?;
        core::ptr::write((*state).storage.as_mut_ptr() as *mut Core, c);
        (*state).magic = CD_MAGIC;
        Ok(())
    })())
}

/// Replace the obstacles (master–slave regrouping, thesis §4.4.2). On an error nothing changes.
///
/// # Safety
/// As `cd_init`.
#[no_mangle]
pub unsafe extern "C" fn cd_set_obstacles(
    state: *mut cd_state,
    obstacles: *const cd_obstacle,
    n: usize,
) -> i32 {
    status((|| {
        let c = core_mut(state)?;
        let mut buf = [Obstacle::EMPTY; CD_MAX_OBSTACLES];
        let obs = self::obstacles(obstacles, n, &mut buf)?;
        c.set_obstacles(obs).map_err(code)
    })())
}

/// One control period: the operator's speed command `operator_cmd[2]` [deg/s] and the measured
/// position `measured[2]` [deg] in, the shaped speed references `out[2]` [deg/s] for the axes'
/// speed loops out (thesis Algorithm 4.1). On an error `out` and the state are unchanged.
///
/// # Safety
/// `state` was passed to `cd_init`; the arrays hold two doubles each (or are NULL).
#[no_mangle]
pub unsafe extern "C" fn cd_step(
    state: *mut cd_state,
    operator_cmd: *const f64,
    measured: *const f64,
    out: *mut f64,
) -> i32 {
    status((|| {
        let c = core_mut(state)?;
        let cmd = pair(operator_cmd)?;
        let pos = pair(measured)?;
        if out.is_null() {
            return Err(CD_NULL_POINTER);
        }
        let (w, _) = c.step(cmd, pos).map_err(code)?;
        put(out, w);
        Ok(())
    })())
}

/// n_c of thesis Eq. 4.7 for the current obstacles into `*n_c`.
///
/// # Safety
/// As `cd_step`.
#[no_mangle]
pub unsafe extern "C" fn cd_equivalent_count(state: *mut cd_state, n_c: *mut u64) -> i32 {
    status((|| {
        let c = core_mut(state)?;
        if n_c.is_null() {
            return Err(CD_NULL_POINTER);
        }
        *n_c = c.n_c();
        Ok(())
    })())
}

/// The plant model of `config` (what the guard predicts; for simulations and tests): one
/// control period from position `pos[2]` and speed `vel[2]` with the speed references
/// `speed[2]`, updated in place.
///
/// # Safety
/// `config` is valid (or NULL); the arrays hold two doubles each (or are NULL).
#[no_mangle]
pub unsafe extern "C" fn cd_plant_step(
    config: *const cd_config,
    pos: *mut f64,
    vel: *mut f64,
    speed: *const f64,
) -> i32 {
    status((|| {
        if config.is_null() {
            return Err(CD_NULL_POINTER);
        }
        let cfg = self::config(&*config)?;
        confmap_controller::controller::check_config(&cfg).map_err(code)?;
        let s = PlantState {
            pos: pair(pos)?,
            vel: pair(vel)?,
        };
        let w = pair(speed)?;
        if !s.pos.iter().chain(&s.vel).chain(&w).all(|v| v.is_finite()) {
            return Err(CD_NON_FINITE);
        }
        let n = cfg.plant.step(s, w);
        put(pos, n.pos);
        put(vel, n.vel);
        Ok(())
    })())
}

/// The position loop in front of End Damping (thesis §4.2.4): speed commands `out[2]` toward
/// `target[2]` from the measured position `pos[2]`, within `config`'s limits.
///
/// # Safety
/// `pl` and `config` are valid (or NULL); the arrays hold two doubles each (or are NULL).
#[no_mangle]
pub unsafe extern "C" fn cd_position_command(
    pl: *mut cd_position_loop,
    config: *const cd_config,
    target: *const f64,
    pos: *const f64,
    out: *mut f64,
) -> i32 {
    status((|| {
        if pl.is_null() || config.is_null() || out.is_null() {
            return Err(CD_NULL_POINTER);
        }
        let cfg = self::config(&*config)?;
        confmap_controller::controller::check_config(&cfg).map_err(code)?;
        let (target, pos) = (pair(target)?, pair(pos)?);
        if !target.iter().chain(&pos).all(|v| v.is_finite()) {
            return Err(CD_NON_FINITE);
        }
        let p = &mut *pl;
        let mut core_pl = PositionLoop {
            target: (p.has_target != 0).then_some(p.target),
            dir: p.dir,
        };
        let w = core_pl.command(target, pos, &cfg.limits);
        p.has_target = core_pl.target.is_some() as i32;
        p.target = core_pl.target.unwrap_or(p.target);
        p.dir = core_pl.dir;
        put(out, w);
        Ok(())
    })())
}

#[cfg(panic = "abort")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // unreachable: the core checks its inputs and has no panicking operation on a reachable
    // path; a handler is still required of a no_std library
    loop {}
}

/// The precompiled `core` of stable Rust is built for unwinding and refers to this symbol from
/// its unwind tables; with panic = "abort" nothing ever unwinds, so it is never called.
#[cfg(panic = "abort")]
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}
