//! Many cases in lockstep: structure-of-arrays lanes, runtime CPU dispatch, rayon over groups.
//!
//! In: a number of cases and a function building case `i`'s [`Setup`] (all of one study, so one
//! topology). Out: one [`CaseOutputs`] per case, in case order. Cases are packed [`LANES`] to a
//! group, each parameter a lane vector with one case per lane ([`GroupLane`]), and a group is run
//! by the same generic step loop as the scalar path ([`super::case::run`]). A lane whose case has
//! ended is masked and stops changing; a group ends when all its lanes have. The last partial group
//! is padded by repeating its last real case; the padding lanes' results are dropped.
//!
//! On x86-64 the group loop is compiled for the three lane types of `crate::model::simd_x86`
//! (AVX-512, AVX2, baseline SSE2) and the best the CPU supports is chosen at run time: one binary,
//! no `-C target-cpu=native`; elsewhere it uses the portable array type `Wide`. The lanes compute
//! exactly the scalar operations, so the outputs are bit-for-bit those of the scalar path, whatever
//! the ISA, the thread count or the group a case falls in. Memory is bounded per chunk: a chunk's
//! setups are built when it starts and only its per-case outputs are kept.

use super::case::{run, Control, NoObserver, Track};
use super::outputs::CaseOutputs;
use super::rk4::Workspace;
use super::setup::Setup;
use crate::model::gear::GearLaw;
use crate::model::system::Params;
use crate::model::Lane;
#[cfg(not(target_arch = "x86_64"))]
use crate::model::Wide;
use rayon::prelude::*;

/// Cases per lockstep group (two AVX-512 registers of `f64`).
pub const LANES: usize = 16;

/// A lane type of eight cases that the batch kernel can pack and unpack.
pub trait GroupLane: Lane {
    fn from_array(a: [f64; LANES]) -> Self;
    fn to_array(self) -> [f64; LANES];
}

#[cfg(target_arch = "x86_64")]
impl<T: crate::model::simd_x86::Pack> GroupLane for T {
    #[inline(always)]
    fn from_array(a: [f64; LANES]) -> Self {
        T::from_array(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        T::to_array(self)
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
}

/// Which path evaluates the cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// One case at a time, `f64`: the readable reference.
    Scalar,
    /// [`LANES`] cases per group, SIMD.
    Lanes,
}

/// The instruction set the lockstep loop runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    Avx512,
    Avx2,
    Portable,
}

impl Isa {
    /// The best this CPU supports.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }
    pub fn as_str(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
        }
    }
}

/// How a batch is run.
#[derive(Debug, Clone, Copy)]
pub struct BatchOptions {
    pub kernel: Kernel,
    /// Worker threads; `None`: all cores.
    pub threads: Option<usize>,
    /// Cases handed to a worker at a time (a multiple of [`LANES`] is best).
    pub chunk_cases: usize,
    /// Order cases by this key (e.g. impact speed) before grouping, so a group's lanes end at
    /// similar times. Results are returned in case order either way.
    pub sort_by_key: bool,
    /// The lockstep ISA; `None`: [`Isa::detect`].
    pub isa: Option<Isa>,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions { kernel: Kernel::Lanes, threads: None, chunk_cases: LANES, sort_by_key: true, isa: None }
    }
}

/// Lane `l` of a group of `n` cases takes case `min(l, n − 1)`: the last partial group is
/// padded by repeating its last real case (its results are dropped).
#[inline(always)]
fn pack<L: GroupLane>(n: usize, f: impl Fn(usize) -> f64) -> L {
    L::from_array(std::array::from_fn(|l| f(l.min(n - 1))))
}

fn pack_vec<L: GroupLane>(lanes: &[&Params<f64>], f: impl Fn(&Params<f64>) -> &Vec<f64>) -> Vec<L> {
    (0..f(lanes[0]).len()).map(|i| pack(lanes.len(), |l| f(lanes[l])[i])).collect()
}

fn pack_gear<L: GroupLane>(lanes: &[&Params<f64>]) -> GearLaw<L> {
    let g = |f: &dyn Fn(&GearLaw<f64>) -> f64| pack(lanes.len(), |l| f(&lanes[l].gear));
    GearLaw {
        inv_travel_ref_per_m: g(&|x| x.inv_travel_ref_per_m),
        load_n: std::array::from_fn(|j| g(&|x| x.load_n[j])),
        unload_n: std::array::from_fn(|j| g(&|x| x.unload_n[j])),
        load_end_slope_n: g(&|x| x.load_end_slope_n),
        unload_end_slope_n: g(&|x| x.unload_end_slope_n),
        solid_travel_m: g(&|x| x.solid_travel_m),
        solid_stiffness_n_per_m: g(&|x| x.solid_stiffness_n_per_m),
        inv_switching_speed_s_per_m: g(&|x| x.inv_switching_speed_s_per_m),
    }
}

/// Packs up to [`LANES`] cases' parameters, padding by repeating the last one.
pub fn pack_params<L: GroupLane>(lanes: &[&Params<f64>]) -> Params<L> {
    Params {
        mass_kg: pack_vec(lanes, |p| &p.mass_kg),
        inv_mass_per_kg: pack_vec(lanes, |p| &p.inv_mass_per_kg),
        friction_capacity_n: pack_vec(lanes, |p| &p.friction_capacity_n),
        contact_k_n_per_m: pack_vec(lanes, |p| &p.contact_k_n_per_m),
        contact_c_n_s_per_m: pack_vec(lanes, |p| &p.contact_c_n_s_per_m),
        link_k_n_per_m: pack_vec(lanes, |p| &p.link_k_n_per_m),
        link_c_n_s_per_m: pack_vec(lanes, |p| &p.link_c_n_s_per_m),
        inv_v0_s_per_m: pack(lanes.len(), |l| lanes[l].inv_v0_s_per_m),
        gear: pack_gear(lanes),
    }
}

/// Runs one group of up to [`LANES`] cases of the same topology in lockstep with the best
/// lane type `isa` allows on this CPU.
pub fn run_group(setups: &[Setup], isa: Isa) -> Vec<CaseOutputs> {
    assert!(!setups.is_empty() && setups.len() <= LANES, "a group holds 1..={LANES} cases");
    #[cfg(target_arch = "x86_64")]
    {
        use crate::model::simd_x86::Sse2;
        match isa {
            // SAFETY: the CPU has the features: checked right here.
            Isa::Avx512 if std::is_x86_feature_detected!("avx512f") => unsafe { group_avx512(setups) },
            Isa::Avx2 if std::is_x86_feature_detected!("avx2") => unsafe { group_avx2(setups) },
            _ => run_group_as::<Sse2>(setups),
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = isa;
        run_group_as::<Wide<LANES>>(setups)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,avx")]
unsafe fn group_avx512(setups: &[Setup]) -> Vec<CaseOutputs> {
    run_group_as::<crate::model::simd_x86::Avx512>(setups)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx")]
unsafe fn group_avx2(setups: &[Setup]) -> Vec<CaseOutputs> {
    run_group_as::<crate::model::simd_x86::Avx2>(setups)
}

/// Packs, runs and unpacks one group; inlined into each ISA's entry point so that the whole step
/// loop is compiled for that ISA.
#[inline(always)]
fn run_group_as<L: GroupLane>(setups: &[Setup]) -> Vec<CaseOutputs> {
    let topo = &setups[0].topology;
    let n = setups.len();
    let params: Vec<&Params<f64>> = setups.iter().map(|s| &s.params).collect();
    let p: Params<L> = pack_params(&params);
    let c = |f: fn(&Control<f64>) -> f64| pack::<L>(n, |l| f(&setups[l].control));
    let ctl = Control {
        step_s: c(|c| c.step_s),
        max_steps: c(|c| c.max_steps),
        rest_speed_m_s: c(|c| c.rest_speed_m_s),
        settle_steps: c(|c| c.settle_steps),
        energy_tolerance: c(|c| c.energy_tolerance),
    };
    let mut y: Vec<L> = (0..topo.state_len()).map(|i| pack(n, |l| setups[l].y0[i])).collect();
    let mut ws = Workspace::new(topo);
    let mut track = Track::new(topo, &p, &y);
    run(topo, &p, &ctl, &mut y, &mut ws, &mut track, &mut NoObserver);
    let lanes = |v: &[L]| -> Vec<[f64; LANES]> { v.iter().map(|w| w.to_array()).collect() };
    let one = |w: L| w.to_array();
    let (y, slip, slip_s, accel) = (
        lanes(&y),
        lanes(&track.max_slip_lading_m),
        lanes(&track.max_slip_on_support_m),
        lanes(&track.peak_accel_m_s2),
    );
    let (status, steps, rest) = (one(track.status), one(track.steps), one(track.rest_steps));
    let (travel, force, e0, res) = (
        one(track.max_gear_travel_m),
        one(track.peak_coupler_force_n),
        one(track.initial_energy_j),
        one(track.energy_residual_j),
    );
    (0..n)
        .map(|l| {
            let col = |v: &[[f64; LANES]]| v.iter().map(|a| a[l]).collect::<Vec<f64>>();
            let t = Track {
                status: status[l],
                steps: steps[l],
                rest_steps: rest[l],
                max_slip_lading_m: col(&slip),
                max_slip_on_support_m: col(&slip_s),
                max_gear_travel_m: travel[l],
                peak_coupler_force_n: force[l],
                peak_accel_m_s2: col(&accel),
                initial_energy_j: e0[l],
                energy_residual_j: res[l],
            };
            CaseOutputs::from_track(topo, &t, &col(&y), setups[l].control.step_s)
        })
        .collect()
}

/// Evaluates `n` cases: `make(i)` builds case `i` (called once per case, when its group starts),
/// `key(i)` orders cases for grouping when `opts.sort_by_key`, `progress(k)` is told after each
/// chunk of `k` cases. Results in case order, bit-identical for every option.
pub fn evaluate<M, K, P>(n: usize, make: M, key: K, opts: &BatchOptions, progress: P) -> Vec<CaseOutputs>
where
    M: Fn(usize) -> Setup + Sync,
    K: Fn(usize) -> f64,
    P: Fn(usize) + Sync,
{
    let mut order: Vec<usize> = (0..n).collect();
    if opts.sort_by_key {
        let keys: Vec<f64> = (0..n).map(&key).collect();
        order.sort_by(|&a, &b| keys[a].total_cmp(&keys[b]).then(a.cmp(&b)));
    }
    let isa = opts.isa.unwrap_or_else(Isa::detect);
    let chunk = opts.chunk_cases.max(1);
    let work = || -> Vec<CaseOutputs> {
        order
            .par_chunks(chunk)
            .flat_map_iter(|ids| {
                let setups: Vec<Setup> = ids.iter().map(|&i| make(i)).collect();
                let out: Vec<CaseOutputs> = match opts.kernel {
                    Kernel::Scalar => setups.iter().map(super::simulate).collect(),
                    Kernel::Lanes => setups.chunks(LANES).flat_map(|g| run_group(g, isa)).collect(),
                };
                progress(ids.len());
                out
            })
            .collect()
    };
    let sorted = match opts.threads {
        Some(t) => rayon::ThreadPoolBuilder::new().num_threads(t).build().expect("thread pool").install(work),
        None => work(),
    };
    let mut out: Vec<Option<CaseOutputs>> = vec![None; n];
    for (&i, o) in order.iter().zip(sorted) {
        out[i] = Some(o);
    }
    out.into_iter().map(|o| o.expect("every case evaluated")).collect()
}
