//! The integrators: fixed-step RK4 (seed eq. 4.5) and the adaptive Rosenbrock 2(3) method,
//! advancing cases to rest.
//!
//! [`Setup`] is what the loop reads; [`rk4`] is one RK4 step and [`case`] its step loop with the
//! stopping rule and trackers; [`rosenbrock`] is one adaptive step and [`adaptive`] its per-lane
//! step loop (own step size and time per lane); [`advance`] runs the method a case names;
//! [`outputs`] names what comes out; [`batch`] runs many cases in lockstep on all cores, RK4 on a
//! loop compiled for the group's shape where it is one of [`shapes`]. The kernel imports only the
//! model, never does IO and never allocates inside its step loops.

pub mod adaptive;
pub mod batch;
pub mod case;
mod ldl;
pub mod outputs;
pub mod rk4;
pub mod rosenbrock;
pub mod setup;
pub mod shapes;

pub use batch::{evaluate, BatchOptions, Isa, Kernel, LANES};
pub use case::{run, Control, Method, NoObserver, Observer, Track};
pub use outputs::{CaseOutputs, Status};
pub use rk4::Workspace;
pub use setup::Setup;

/// Runs one case on the scalar path, with an observer; returns its outputs and final state.
pub fn simulate_with<O: Observer<f64>>(s: &Setup, observer: &mut O) -> (CaseOutputs, Vec<f64>) {
    let mut y = s.y0.clone();
    let mut p = s.params.clone();
    let mut track = Track::new(&s.topology, &p, &y);
    advance(&s.topology, &mut p, &s.control, &mut y, &mut track, observer);
    (CaseOutputs::from_track(s, &track, &y), y)
}

/// Runs every lane from `y` to its end with the method `ctl` names (its buffers made here,
/// before the loop).
#[inline(always)]
pub fn advance<L: crate::model::Lane, O: Observer<L>>(
    topo: &crate::model::system::Topology,
    p: &mut crate::model::system::Params<L>,
    ctl: &Control<L>,
    y: &mut [L],
    track: &mut Track<L>,
    observer: &mut O,
) {
    match ctl.method {
        Method::Rk4 => run(topo, p, ctl, y, &mut Workspace::new(topo), track, observer),
        Method::Adaptive => {
            adaptive::run(topo, p, ctl, y, &mut rosenbrock::RosenbrockWorkspace::new(topo), track, observer)
        }
    }
}

/// Runs one case on the scalar path.
pub fn simulate(s: &Setup) -> CaseOutputs {
    simulate_with(s, &mut NoObserver).0
}
