//! Cases into lanes and back: the first [`LANES`] cases of a queue packed into lane vectors,
//! one case per lane ([`pack_group`]), and the [`Queue`] that, each time a lane's case ends,
//! takes its outputs out of the lane and loads the next case into it, value by value. A queue
//! of fewer than [`LANES`] cases is padded by repeating its last case; the padding lanes'
//! results are dropped.

use super::control::Control;
use super::feed::Feed;
use super::outputs::{CaseOutputs, EndState};
use super::setup::Setup;
use super::track::Track;
use crate::model::gear_surface::GearSurface;
use crate::model::system::Params;
use crate::model::Lane;
#[cfg(not(target_arch = "x86_64"))]
use crate::model::Wide;
use std::sync::atomic::{AtomicBool, Ordering};

/// Cases per lockstep group: the width of every x86-64 lane type (two AVX-512 registers of
/// `f64`).
pub const LANES: usize = 16;
#[cfg(target_arch = "x86_64")]
const _: () = assert!(LANES == crate::model::lane::simd_x86::WIDTH);

/// A lane type of [`LANES`] cases that the batch kernel can pack and unpack.
pub trait GroupLane: Lane {
    fn from_array(a: [f64; LANES]) -> Self;
    fn to_array(self) -> [f64; LANES];
    /// The lanes in place (plain memory access, no vector instruction).
    fn lanes(&self) -> &[f64; LANES];
    fn lanes_mut(&mut self) -> &mut [f64; LANES];
}

#[cfg(target_arch = "x86_64")]
impl<T: crate::model::lane::simd_x86::Pack> GroupLane for T {
    #[inline(always)]
    fn from_array(a: [f64; LANES]) -> Self {
        T::from_array(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        T::to_array(self)
    }
    #[inline(always)]
    fn lanes(&self) -> &[f64; LANES] {
        T::lanes(self)
    }
    #[inline(always)]
    fn lanes_mut(&mut self) -> &mut [f64; LANES] {
        T::lanes_mut(self)
    }
}

#[cfg(not(target_arch = "x86_64"))]
impl GroupLane for Wide<LANES> {
    #[inline(always)]
    fn from_array(a: [f64; LANES]) -> Self {
        Wide(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        self.0
    }
    #[inline(always)]
    fn lanes(&self) -> &[f64; LANES] {
        &self.0
    }
    #[inline(always)]
    fn lanes_mut(&mut self) -> &mut [f64; LANES] {
        &mut self.0
    }
}

/// Sets lane `l` of `v` to `x`. Loading and unloading cases go through these two, one value at
/// a time: as scalar memory accesses they need no vector instruction, so they cost the same
/// whether or not the caller was compiled for the lane type's ISA (the queue's refill is not).
#[inline(always)]
fn set_lane<L: GroupLane>(v: &mut L, l: usize, x: f64) {
    v.lanes_mut()[l] = x;
}

/// Lane `l` of `v`.
#[inline(always)]
fn lane<L: GroupLane>(v: &L, l: usize) -> f64 {
    v.lanes()[l]
}

/// Calls `f` on every lane value of `p` with the matching value of the one-case `s`, in one
/// fixed order (every element kind alike: its coefficient array, coefficient by coefficient).
fn params_pairs<L: GroupLane>(p: &mut Params<L>, s: &Params<f64>, mut f: impl FnMut(&mut L, f64)) {
    for (v, &x) in p.mass_kg.iter_mut().zip(&s.mass_kg) {
        f(v, x);
    }
    for (v, &x) in p.inv_mass_per_kg.iter_mut().zip(&s.inv_mass_per_kg) {
        f(v, x);
    }
    for (c, sc) in p.elements.iter_mut().zip(&s.elements) {
        for (v, &x) in c.iter_mut().zip(sc) {
            f(v, x);
        }
    }
    for (c, sc) in p.couplings.iter_mut().zip(&s.couplings) {
        c.pairs(sc, &mut f);
    }
    for (c, sc) in p.brakes.iter_mut().zip(&s.brakes) {
        for (v, &x) in c.iter_mut().zip(sc) {
            f(v, x);
        }
    }
    p.surface.pairs(&s.surface, &mut f);
}

/// Calls `f` on every per-lane field of `c` with the matching one of `s` (the method is the
/// group's, not a lane's).
fn control_pairs<L: GroupLane>(c: &mut Control<L>, s: &Control<f64>, mut f: impl FnMut(&mut L, f64)) {
    f(&mut c.step_s, s.step_s);
    f(&mut c.max_steps, s.max_steps);
    f(&mut c.settle_steps, s.settle_steps);
    f(&mut c.energy_tolerance, s.energy_tolerance);
    f(&mut c.tolerance_m, s.tolerance_m);
    f(&mut c.t_end_s, s.t_end_s);
    f(&mut c.settle_time_s, s.settle_time_s);
    f(&mut c.max_step_s, s.max_step_s);
}

/// Calls `f` on every lane value of `t` with the matching value of the one-case `s`.
fn track_pairs<L: GroupLane>(t: &mut Track<L>, s: &mut Track<f64>, mut f: impl FnMut(&mut L, &mut f64)) {
    let scalars = [
        (&mut t.status, &mut s.status),
        (&mut t.steps, &mut s.steps),
        (&mut t.rest_steps, &mut s.rest_steps),
        (&mut t.max_gear_travel_m, &mut s.max_gear_travel_m),
        (&mut t.peak_coupler_force_n, &mut s.peak_coupler_force_n),
        (&mut t.work_break_j, &mut s.work_break_j),
        (&mut t.work_plastic_j, &mut s.work_plastic_j),
        (&mut t.initial_energy_j, &mut s.initial_energy_j),
        (&mut t.energy_residual_j, &mut s.energy_residual_j),
        (&mut t.time_s, &mut s.time_s),
        (&mut t.rest_time_s, &mut s.rest_time_s),
        (&mut t.rejected, &mut s.rejected),
        (&mut t.collapsed, &mut s.collapsed),
        (&mut t.loop_extrapolated, &mut s.loop_extrapolated),
    ];
    for (v, x) in scalars {
        f(v, x);
    }
    let vectors = [
        (&mut t.max_slip_lading_m, &mut s.max_slip_lading_m),
        (&mut t.max_towards_impact_m, &mut s.max_towards_impact_m),
        (&mut t.max_away_from_impact_m, &mut s.max_away_from_impact_m),
        (&mut t.max_slip_on_support_m, &mut s.max_slip_on_support_m),
        (&mut t.peak_accel_m_s2, &mut s.peak_accel_m_s2),
        (&mut t.peak_element_force_n, &mut s.peak_element_force_n),
        (&mut t.broken, &mut s.broken),
        (&mut t.permanent_m, &mut s.permanent_m),
        (&mut t.peak_buff_force_n, &mut s.peak_buff_force_n),
        (&mut t.peak_draft_force_n, &mut s.peak_draft_force_n),
        (&mut t.max_coupling_travel_m, &mut s.max_coupling_travel_m),
        (&mut t.max_state, &mut s.max_state),
    ];
    for (vs, xs) in vectors {
        for (v, x) in vs.iter_mut().zip(xs.iter_mut()) {
            f(v, x);
        }
    }
}

/// A one-case track and state reused for every case a group loads and unloads, so that moving
/// a case into or out of a lane allocates nothing.
struct Scratch {
    track: Track<f64>,
    y: Vec<f64>,
}

impl Scratch {
    fn new(s: &Setup) -> Self {
        Scratch { track: Track::new(&s.topology, &s.params, &s.y0), y: s.y0.clone() }
    }
}

/// Loads case `s` into lane `l`: its parameters, control, initial state and a fresh track.
fn load_lane<L: GroupLane>(
    s: &Setup,
    l: usize,
    p: &mut Params<L>,
    ctl: &mut Control<L>,
    y: &mut [L],
    track: &mut Track<L>,
    scratch: &mut Scratch,
) {
    params_pairs(p, &s.params, |v, x| set_lane(v, l, x));
    control_pairs(ctl, &s.control, |v, x| set_lane(v, l, x));
    for (v, &x) in y.iter_mut().zip(&s.y0) {
        set_lane(v, l, x);
    }
    scratch.track.reset(&s.topology, &s.params, &s.y0);
    track_pairs(track, &mut scratch.track, |v, x| set_lane(v, l, *x));
}

/// The outputs of the case in lane `l` from its track and state (every field of the scratch
/// track is overwritten by the lane's).
fn unload_lane<L: GroupLane>(
    s: &Setup,
    l: usize,
    p: &Params<L>,
    track: &mut Track<L>,
    y: &[L],
    scratch: &mut Scratch,
) -> CaseOutputs {
    track_pairs(track, &mut scratch.track, |v, x| *x = lane(v, l));
    scratch.y.clear();
    scratch.y.extend(y.iter().map(|v| lane(v, l)));
    let mut out = CaseOutputs::from_track(s, &scratch.track, &scratch.y);
    if s.keep_end {
        let elements = p.elements.iter().map(|c| c.map(|v| lane(&v, l))).collect();
        out.end = Some(Box::new(EndState { y: scratch.y.clone(), elements }));
    }
    out
}

/// The lanes of a mask, as booleans.
#[inline(always)]
fn mask_lanes<L: GroupLane>(m: L::Mask) -> [bool; LANES] {
    L::select(m, L::splat(1.0), L::splat(0.0)).to_array().map(|x| x == 1.0)
}

/// The first [`LANES`] cases of `setups` packed into lanes (lane `l` holding case
/// `min(l, n − 1)`: a group of fewer cases is padded by repeating its last one, whose extra
/// lanes' results are dropped), with their tracks.
pub fn pack_group<L: GroupLane>(setups: &[Setup]) -> (Params<L>, Control<L>, Vec<L>, Track<L>) {
    let first = &setups[0];
    let splat = |x: &f64| L::splat(*x);
    let fp = &first.params;
    let mut p = Params {
        mass_kg: fp.mass_kg.iter().map(splat).collect(),
        inv_mass_per_kg: fp.inv_mass_per_kg.iter().map(splat).collect(),
        elements: fp.elements.iter().map(|c| c.map(L::splat)).collect(),
        couplings: fp.couplings.iter().map(|c| c.map(L::splat)).collect(),
        brakes: fp.brakes.iter().map(|c| c.map(L::splat)).collect(),
        surface: GearSurface::constant(&fp.couplings[0].law.map(L::splat)),
    };
    p.surface.degree = fp.surface.degree;
    let c = &first.control;
    let mut ctl = Control {
        step_s: L::splat(c.step_s),
        max_steps: L::splat(c.max_steps),
        settle_steps: L::splat(c.settle_steps),
        energy_tolerance: L::splat(c.energy_tolerance),
        method: c.method,
        tolerance_m: L::splat(c.tolerance_m),
        t_end_s: L::splat(c.t_end_s),
        settle_time_s: L::splat(c.settle_time_s),
        max_step_s: L::splat(c.max_step_s),
    };
    let mut y: Vec<L> = first.y0.iter().map(splat).collect();
    let mut track = Track::new(&first.topology, &p, &y);
    let n = setups.len().min(LANES);
    let mut scratch = Scratch::new(first);
    for l in 0..LANES {
        load_lane(&setups[l.min(n - 1)], l, &mut p, &mut ctl, &mut y, &mut track, &mut scratch);
    }
    (p, ctl, y, track)
}

/// The cases of one run of a group's lanes, and their outputs: the first [`LANES`] start in
/// the lanes ([`pack_group`]); each later one takes the first lane whose case has ended.
pub struct Queue<'a> {
    setups: &'a [Setup],
    /// Once set, no further case is loaded: the cases in the lanes run to their end and, if
    /// cases were left unloaded, the queue has no outputs ([`Queue::outputs`]).
    cancel: Option<&'a AtomicBool>,
    scratch: Scratch,
    /// The next case to load.
    next: usize,
    /// The case in each lane and the pass it started after; `None` for padding and idle lanes.
    lane_case: [Option<(usize, usize)>; LANES],
    outputs: Vec<Option<CaseOutputs>>,
    /// Passes run by lanes holding a case, and passes of the run (the last `pass` seen).
    pub useful_lane_passes: u64,
    pub passes: u64,
}

impl<'a> Queue<'a> {
    /// The queue of `setups` (at least one), its first [`LANES`] in the lanes, stopped early
    /// by `cancel` (see [`Queue::outputs`]).
    pub fn new(setups: &'a [Setup], cancel: Option<&'a AtomicBool>) -> Self {
        let n = setups.len().min(LANES);
        Queue {
            setups,
            cancel,
            scratch: Scratch::new(&setups[0]),
            next: n,
            lane_case: std::array::from_fn(|l| (l < n).then_some((l, 0))),
            outputs: vec![None; setups.len()],
            useful_lane_passes: 0,
            passes: 0,
        }
    }

    /// Every case's outputs, in queue order; `None` when the cancel flag stopped the queue
    /// before every case ran.
    pub fn outputs(self) -> Option<Vec<CaseOutputs>> {
        self.outputs.into_iter().collect()
    }
}

impl<L: GroupLane> Feed<L> for Queue<'_> {
    fn refill(
        &mut self,
        ended: L::Mask,
        pass: usize,
        p: &mut Params<L>,
        ctl: &mut Control<L>,
        y: &mut [L],
        track: &mut Track<L>,
    ) -> L::Mask {
        self.passes = pass as u64;
        let mut refilled = [0.0; LANES];
        for (l, ended) in mask_lanes::<L>(ended).into_iter().enumerate() {
            if !ended {
                continue;
            }
            if let Some((case, start)) = self.lane_case[l].take() {
                self.outputs[case] = Some(unload_lane(&self.setups[case], l, p, track, y, &mut self.scratch));
                self.useful_lane_passes += (pass - start) as u64;
            }
            let cancelled = self.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
            if self.next < self.setups.len() && !cancelled {
                load_lane(&self.setups[self.next], l, p, ctl, y, track, &mut self.scratch);
                self.lane_case[l] = Some((self.next, pass));
                self.next += 1;
                refilled[l] = 1.0;
            }
        }
        L::from_array(refilled).gt(L::splat(0.5))
    }
}
