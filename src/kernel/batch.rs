//! Many cases in lockstep: structure-of-arrays lanes, runtime CPU dispatch, rayon over groups.
//!
//! In: a number of cases and a function building case `i`'s [`Setup`] (all of one study, so one
//! topology). Out: one [`CaseOutputs`] per case, in case order. Cases are packed [`LANES`] to a
//! group, each parameter a [`Wide`] vector with one case per lane, and a group is run by the same
//! generic step loop as the scalar path ([`super::case::run`]) instantiated for `Wide`. A lane whose
//! case has ended is masked and stops changing; a group ends when all its lanes have. The last
//! partial group is padded by repeating its last real case; the padding lanes' results are dropped.
//!
//! The group loop is compiled three times, for AVX-512, AVX2 and baseline x86-64 (SSE2) or the
//! target's default elsewhere, and the best the CPU supports is chosen at run time: one binary,
//! no `-C target-cpu=native`. The lanes compute exactly the scalar operations, so the outputs are
//! bit-for-bit those of the scalar path, whatever the ISA, the thread count or the group a case
//! falls in. Memory is bounded per group: a group's setups are built when it starts and only its
//! per-case outputs are kept.

use super::case::{run, Control, NoObserver, Track};
use super::outputs::CaseOutputs;
use super::rk4::Workspace;
use super::setup::Setup;
use crate::model::gear::GearLaw;
use crate::model::system::{Params, Topology};
use crate::model::Wide;
use rayon::prelude::*;

/// Cases per lockstep group (one AVX-512 register of `f64`).
pub const LANES: usize = 8;
/// The lane type of the lockstep path.
pub type W = Wide<LANES>;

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
        BatchOptions {
            kernel: Kernel::Lanes,
            threads: None,
            chunk_cases: 64,
            sort_by_key: true,
            isa: None,
        }
    }
}

fn pack_vec(lanes: &[&Params<f64>], f: impl Fn(&Params<f64>) -> &Vec<f64>) -> Vec<W> {
    let n = f(lanes[0]).len();
    (0..n)
        .map(|i| W::from_fn(|l| f(lanes[l.min(lanes.len() - 1)])[i]))
        .collect()
}

fn pack(lanes: &[&Params<f64>], f: impl Fn(&Params<f64>) -> f64) -> W {
    W::from_fn(|l| f(lanes[l.min(lanes.len() - 1)]))
}

fn pack_gear(lanes: &[&Params<f64>]) -> GearLaw<W> {
    let g = |f: &dyn Fn(&GearLaw<f64>) -> f64| pack(lanes, |p| f(&p.gear));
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
pub fn pack_params(lanes: &[&Params<f64>]) -> Params<W> {
    Params {
        mass_kg: pack_vec(lanes, |p| &p.mass_kg),
        inv_mass_per_kg: pack_vec(lanes, |p| &p.inv_mass_per_kg),
        friction_capacity_n: pack_vec(lanes, |p| &p.friction_capacity_n),
        contact_k_n_per_m: pack_vec(lanes, |p| &p.contact_k_n_per_m),
        contact_c_n_s_per_m: pack_vec(lanes, |p| &p.contact_c_n_s_per_m),
        link_k_n_per_m: pack_vec(lanes, |p| &p.link_k_n_per_m),
        link_c_n_s_per_m: pack_vec(lanes, |p| &p.link_c_n_s_per_m),
        inv_v0_s_per_m: pack(lanes, |p| p.inv_v0_s_per_m),
        gear: pack_gear(lanes),
    }
}

/// Runs one group of up to [`LANES`] cases of the same topology in lockstep.
pub fn run_group(setups: &[Setup], isa: Isa) -> Vec<CaseOutputs> {
    assert!(
        !setups.is_empty() && setups.len() <= LANES,
        "a group holds 1..={LANES} cases"
    );
    let topo = &setups[0].topology;
    let last = setups.len() - 1;
    let params: Vec<&Params<f64>> = setups.iter().map(|s| &s.params).collect();
    let p = pack_params(&params);
    let c = |f: fn(&Control<f64>) -> f64| W::from_fn(|l| f(&setups[l.min(last)].control));
    let ctl = Control {
        step_s: c(|c| c.step_s),
        max_steps: c(|c| c.max_steps),
        rest_speed_m_s: c(|c| c.rest_speed_m_s),
        settle_steps: c(|c| c.settle_steps),
        energy_tolerance: c(|c| c.energy_tolerance),
    };
    let mut y: Vec<W> = (0..topo.state_len())
        .map(|i| W::from_fn(|l| setups[l.min(last)].y0[i]))
        .collect();
    let mut ws = Workspace::new(topo);
    let mut track = Track::new(topo, &p, &y);
    run_dispatch(isa, topo, &p, &ctl, &mut y, &mut ws, &mut track);
    (0..setups.len())
        .map(|l| {
            let lane = |v: &Vec<W>| v.iter().map(|w| w.lane(l)).collect::<Vec<f64>>();
            let t = Track {
                status: track.status.lane(l),
                steps: track.steps.lane(l),
                rest_steps: track.rest_steps.lane(l),
                max_slip_lading_m: lane(&track.max_slip_lading_m),
                max_slip_on_support_m: lane(&track.max_slip_on_support_m),
                max_gear_travel_m: track.max_gear_travel_m.lane(l),
                peak_coupler_force_n: track.peak_coupler_force_n.lane(l),
                peak_accel_m_s2: lane(&track.peak_accel_m_s2),
                initial_energy_j: track.initial_energy_j.lane(l),
                energy_residual_j: track.energy_residual_j.lane(l),
            };
            CaseOutputs::from_track(topo, &t, &lane(&y), setups[l].control.step_s)
        })
        .collect()
}

fn run_dispatch(
    isa: Isa,
    topo: &Topology,
    p: &Params<W>,
    ctl: &Control<W>,
    y: &mut [W],
    ws: &mut Workspace<W>,
    track: &mut Track<W>,
) {
    #[cfg(target_arch = "x86_64")]
    {
        match isa {
            // SAFETY: the CPU supports the features (checked by `Isa::detect`; a caller asking for
            // an ISA explicitly is checked again here).
            Isa::Avx512 if std::is_x86_feature_detected!("avx512f") => {
                return unsafe { run_avx512(topo, p, ctl, y, ws, track) };
            }
            Isa::Avx2 if std::is_x86_feature_detected!("avx2") => {
                return unsafe { run_avx2(topo, p, ctl, y, ws, track) };
            }
            _ => {}
        }
    }
    let _ = isa;
    run(topo, p, ctl, y, ws, track, &mut NoObserver);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,avx")]
unsafe fn run_avx512(
    topo: &Topology,
    p: &Params<W>,
    ctl: &Control<W>,
    y: &mut [W],
    ws: &mut Workspace<W>,
    track: &mut Track<W>,
) {
    run(topo, p, ctl, y, ws, track, &mut NoObserver);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx")]
unsafe fn run_avx2(
    topo: &Topology,
    p: &Params<W>,
    ctl: &Control<W>,
    y: &mut [W],
    ws: &mut Workspace<W>,
    track: &mut Track<W>,
) {
    run(topo, p, ctl, y, ws, track, &mut NoObserver);
}

/// Evaluates `n` cases: `make(i)` builds case `i` (called once per case, when its group starts),
/// `key(i)` orders cases for grouping when `opts.sort_by_key`, `progress(k)` is told after each
/// chunk of `k` cases. Results in case order, bit-identical for every option.
pub fn evaluate<M, K, P>(
    n: usize,
    make: M,
    key: K,
    opts: &BatchOptions,
    progress: P,
) -> Vec<CaseOutputs>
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
                    Kernel::Lanes => setups
                        .chunks(LANES)
                        .flat_map(|g| run_group(g, isa))
                        .collect(),
                };
                progress(ids.len());
                out
            })
            .collect()
    };
    let sorted = match opts.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .expect("thread pool")
            .install(work),
        None => work(),
    };
    let mut out: Vec<Option<CaseOutputs>> = vec![None; n];
    for (&i, o) in order.iter().zip(sorted) {
        out[i] = Some(o);
    }
    out.into_iter()
        .map(|o| o.expect("every case evaluated"))
        .collect()
}
