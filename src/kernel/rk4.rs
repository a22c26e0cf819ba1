//! The RK4 step loop: every lane advanced by the classic fixed-step RK4 step of
//! [`super::rk4_step`] (seed eq. 4.5), all lanes with the same step count, until all have ended.
//!
//! In: a topology, parameters and [`Control`] for one case or one case per lane, and the initial
//! state. Out: a [`Track`] per lane holding the extremes the per-case outputs need and the
//! case's status. Lanes whose case has ended are masked and stop changing; the loop ends when
//! every lane has ended and the [`Feed`] has no further case for it. The loop allocates nothing and does no IO (its buffers are made before
//! it starts); an [`Observer`] may look at each step (the single-case trace uses one; the batch
//! path passes `NoObserver`).
//!
//! Each step, on the state `y_n`:
//! 1. *plastic flow* and *breaking* ([`super::breaking`]);
//! 2. the *stopping rule* ([`super::stop`]), the rest criterion counted in steps;
//! 3. one RK4 step;
//! 4. the lanes whose case ended: the energy check ([`super::stop`]), then the next case from
//!    the feed.

use super::breaking::{break_elements, deform_elements};
use super::control::Control;
use super::feed::Feed;
use super::observer::Observer;
use super::rk4_step::{finish_step, first_stage, Step, Workspace};
use super::stop::{close_energy, rest_test, stop};
use super::track::{observe_extremes, Track};
use crate::model::system::{start_step, Params, Topology};
use crate::model::Lane;

/// Runs every lane from `y` (initial state, advanced in place) until all have ended and `feed`
/// has no case left for them. `p` holds the parameters at the start; elements that break are
/// switched off in `p` as the case runs. A lane whose case ends has its track closed and is
/// handed to `feed`, which may load the next case into it ([`super::feed`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn run<L: Lane, O: Observer<L>, F: Feed<L>>(
    topo: &Topology,
    p: &mut Params<L>,
    ctl: &mut Control<L>,
    y: &mut [L],
    ws: &mut Workspace<L>,
    track: &mut Track<L>,
    observer: &mut O,
    feed: &mut F,
) {
    let zero = L::splat(0.0);
    let one = L::splat(1.0);
    let any_breakable = topo.any_breakable();
    let any_deformable = topo.any_deformable();
    let mut h = Step::new(ctl.step_s);
    let mut step = 0usize;
    loop {
        let running = track.running();
        if !L::any(running) {
            break;
        }
        let mut c = first_stage(topo, p, y, ws);
        if any_deformable {
            deform_elements(topo, p, y, running, track);
        }
        let relaw = start_step(topo, p, y, running, &mut track.loop_extrapolated);
        let broke = any_breakable && break_elements(topo, p, y, &ws.element_force_n, running, track);
        if relaw || broke {
            c = first_stage(topo, p, y, ws);
        }
        observe_extremes(topo, y, &ws.k1, &ws.element_force_n, &ws.couplers, running, track);

        let at_rest = rest_test(topo, p, y, &ws.couplers, &ws.element_elastic_n, &mut ws.body_scratch);
        track.rest_steps = L::select(at_rest, track.rest_steps + one, zero);
        let settled = ctl.settle_steps.le(track.rest_steps);
        let out_of_time = ctl.max_steps.le(track.steps);
        let active = stop(track, running, y, settled, out_of_time);

        observer.on_step(step, y, &ws.k1, &c, &ws.element_force_n);
        if L::any(active) {
            finish_step(topo, p, &h, active, y, ws);
            track.steps = L::select(active, track.steps + one, track.steps);
        }
        step += 1;
        let ended = L::and(running, L::not(active));
        if L::any(ended) {
            close_energy(topo, p, ctl, y, track, ended);
            if L::any(feed.refill(ended, step, p, ctl, y, track)) {
                h = Step::new(ctl.step_s);
            }
        }
    }
}
