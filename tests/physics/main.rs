//! The physics test binary: the kernel and the model against known answers (closed forms,
//! conservation, the seed paper's findings), the adaptive method against RK4, the lockstep
//! path against the scalar path, the securement elements and the fitted draft gear.

#[path = "../common/mod.rs"]
mod common;

mod adaptive;
mod cars;
mod closed_form;
mod couplings;
mod gear_fit;
mod lockstep;
mod paper_findings;
mod restraints;
mod securement;
mod study_shapes;
