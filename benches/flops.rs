//! Counts the floating-point operations of one case-step (one RK4 step of one case, with its
//! tracking and stopping rule) on the seed's double stack, by running the real step loop with a
//! lane type that counts every operation it performs.
//!
//! Run: `cargo bench --bench flops`. Counted per lane: `+ − × ÷` (flops proper), `min`/`max`,
//! `abs`/`neg`, comparisons and selects (reported separately: they are SIMD instructions too,
//! but not floating-point arithmetic).

use railimpact::kernel::feed::NoFeed;
use railimpact::kernel::{run, Control, NoObserver, Track, Workspace};
use railimpact::model::gear_surface::GearSurface;
use railimpact::model::system::Params;
use railimpact::model::Lane;
use railimpact::study::{gear_fit, load_study, setup};
use std::cell::Cell;
use std::ops::{Add, Div, Mul, Neg, Sub};
use std::path::Path;

thread_local! {
    static COUNTS: [Cell<u64>; 6] = Default::default();
}
const ARITH: usize = 0;
const DIV: usize = 1;
const MINMAX: usize = 2;
const SIGN: usize = 3;
const CMP: usize = 4;
const SELECT: usize = 5;

fn tick(k: usize) {
    COUNTS.with(|c| c[k].set(c[k].get() + 1));
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct C(f64);

impl Add for C {
    type Output = C;
    fn add(self, o: C) -> C {
        tick(ARITH);
        C(self.0 + o.0)
    }
}
impl Sub for C {
    type Output = C;
    fn sub(self, o: C) -> C {
        tick(ARITH);
        C(self.0 - o.0)
    }
}
impl Mul for C {
    type Output = C;
    fn mul(self, o: C) -> C {
        tick(ARITH);
        C(self.0 * o.0)
    }
}
impl Div for C {
    type Output = C;
    fn div(self, o: C) -> C {
        tick(DIV);
        C(self.0 / o.0)
    }
}
impl Neg for C {
    type Output = C;
    fn neg(self) -> C {
        tick(SIGN);
        C(-self.0)
    }
}

impl Lane for C {
    type Mask = bool;
    const WIDTH: usize = 1;
    fn splat(v: f64) -> C {
        C(v)
    }
    fn min(self, o: C) -> C {
        tick(MINMAX);
        C(Lane::min(self.0, o.0))
    }
    fn max(self, o: C) -> C {
        tick(MINMAX);
        C(Lane::max(self.0, o.0))
    }
    fn abs(self) -> C {
        tick(SIGN);
        C(self.0.abs())
    }
    fn gt(self, o: C) -> bool {
        tick(CMP);
        self.0 > o.0
    }
    fn le(self, o: C) -> bool {
        tick(CMP);
        self.0 <= o.0
    }
    fn select(m: bool, a: C, b: C) -> C {
        tick(SELECT);
        if m {
            a
        } else {
            b
        }
    }
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    fn not(a: bool) -> bool {
        !a
    }
    fn any(a: bool) -> bool {
        a
    }
    fn powf(self, e: C) -> C {
        C(self.0.powf(e.0))
    }
    fn is_finite(self) -> bool {
        tick(CMP);
        self.0.is_finite()
    }
}

fn lift(v: &[f64]) -> Vec<C> {
    v.iter().map(|&x| C(x)).collect()
}

fn main() {
    let study =
        load_study(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_case1.toml"), &[]).expect("study");
    let fit = gear_fit(&study).expect("fit");
    let s = setup(&study, &fit);
    let p = &s.params;
    let couplings = p.couplings.iter().map(|c| c.map(C)).collect();
    let mut pc = Params {
        mass_kg: lift(&p.mass_kg),
        inv_mass_per_kg: lift(&p.inv_mass_per_kg),
        elements: p.elements.iter().map(|c| c.map(C)).collect(),
        couplings,
        brakes: p.brakes.iter().map(|c| c.map(C)).collect(),
        surface: GearSurface::constant(&p.couplings[0].law.map(C)),
    };
    let c = &s.control;
    let mut ctl = Control {
        step_s: C(c.step_s),
        max_steps: C(c.max_steps),
        settle_steps: C(c.settle_steps),
        energy_tolerance: C(c.energy_tolerance),
        method: c.method,
        tolerance_m: C(c.tolerance_m),
        t_end_s: C(c.t_end_s),
        settle_time_s: C(c.settle_time_s),
        max_step_s: C(c.max_step_s),
    };
    let mut y = lift(&s.y0);
    let mut ws = Workspace::new(&s.topology);
    let mut track = Track::new(&s.topology, &pc, &y);
    COUNTS.with(|c| c.iter().for_each(|x| x.set(0)));
    run(&s.topology, &mut pc, &mut ctl, &mut y, &mut ws, &mut track, &mut NoObserver, &mut NoFeed);
    let steps = track.steps.0;
    let counts: Vec<f64> = COUNTS.with(|c| c.iter().map(|x| x.get() as f64 / steps).collect());
    let flops = counts[ARITH] + counts[DIV];
    println!("paper case 1 at 7 km/h, {} steps; per case-step:", steps);
    println!("  add/sub/mul: {:.1}, div: {:.2}  -> {:.1} flops", counts[ARITH], counts[DIV], flops);
    println!(
        "  min/max: {:.1}, abs/neg: {:.1}, compare: {:.1}, select: {:.1}",
        counts[MINMAX], counts[SIGN], counts[CMP], counts[SELECT]
    );
    println!("  all lane operations: {:.1}", counts.iter().sum::<f64>());
}
