//! The physics: forces and the equations of motion, pure functions generic over [`Lane`].
//!
//! Nothing here does IO, allocates in an evaluation, or knows about the integrator or the study
//! files. The governing equations are in [`system`] (seed eqs. 3.1–3.4, 4.1–4.3), the draft-gear
//! law in [`gear`] (eq. 3.2), the couplings between two cars (each kind one file behind the
//! [`coupling::CouplingLaw`] trait: the AAR coupler, an end-of-car cushioning unit, side buffers
//! and a screw coupling) in [`coupling`] and a car's brakes in [`brake`]. Every element between bodies is one file behind the
//! [`element::Element`] trait, with its parameters ([`param::ParamSpec`]), force, energy, power
//! and outputs: friction contacts (eq. 4.4), spring-damper links (eqs. 3.3–3.4), direct lashings,
//! blocking and top-over lashings. The lane types the physics is instantiated for (one case, or
//! one case per SIMD lane) are in [`lane`].

pub mod brake;
pub mod coupling;
pub mod element;
pub mod gear;
pub mod gear_surface;
pub mod jacobian;
pub mod lane;
pub mod one_sided;
pub mod param;
pub mod slot;
pub mod system;

use element::elements;

// The registered element kinds: `Variant => file::Type`. A new kind is one more line here.
elements! {
    Friction => friction::Friction,
    SpringDamper => spring_damper::SpringDamper,
    DirectLashing => direct_lashing::DirectLashing,
    Blocking => blocking::Blocking,
    TopOverLashing => top_over_lashing::TopOverLashing,
    // A toy kind of the unit tests, proving `docs/architecture.md`'s list complete.
    #[cfg(test)]
    ToySpring => toy_spring::ToySpring,
}

pub use lane::{wide, Lane, Wide, WideMask};
