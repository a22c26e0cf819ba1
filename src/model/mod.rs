//! The physics: forces and the equations of motion, pure functions generic over [`Lane`].
//!
//! Nothing here does IO, allocates in an evaluation, or knows about the integrator. The governing
//! equations are in [`system`] (seed eqs. 3.1–3.4, 4.1–4.3), the draft-gear law in [`gear`]
//! (eq. 3.2), friction and spring-dampers in [`contact`] (eq. 4.4).

pub mod contact;
pub mod gear;
pub mod lane;
#[cfg(target_arch = "x86_64")]
pub mod simd_x86;
pub mod system;
pub mod wide;

pub use lane::Lane;
pub use wide::{Wide, WideMask};
