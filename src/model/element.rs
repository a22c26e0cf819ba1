//! The interface every element of the model implements, and the dispatch over the registered kinds.
//!
//! An element acts between an *anchor* body and a *body* (a lading): a friction contact, a
//! spring-damper link, a lashing, a blocking; or it modifies another element (a top-over lashing
//! presses a lading down, raising the normal force of the friction contacts beneath it). Each kind
//! is one file holding its parameters ([`ParamSpec`] table), its force law, its stored energy, its
//! dissipated power and its per-case outputs, all behind the [`Element`] trait. The kernel never
//! learns the kinds: it loops over [`Slot`](super::slot::Slot)s and calls [`Kind::eval`](super::Kind::eval), a `match` the compiler
//! resolves per element with every arm inlined, for one `f64` or one lane vector alike.
//!
//! Conventions: `dx = x_anchor − x_body`, `dv = ẋ_anchor − ẋ_body`; [`Eval::force_n`] is the force
//! on the body along +x (the anchor feels the opposite). An element's per-lane numbers are a fixed
//! array of [`COEFFS`] coefficients, so the batch kernel packs every kind the same way.
//!
//! Registering a new kind is one line in the `elements!` list of `src/model/mod.rs`.

use super::lane::Lane;
use super::param::ParamSpec;

/// Per-lane coefficients an element carries.
pub const COEFFS: usize = 8;

/// One element's coefficients, one `L` each.
pub type Coeffs<L> = [L; COEFFS];

/// How an element is attached, which decides the keys that place it in a study file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Attach {
    /// A lading's contact with what it stands on, declared in the lading's own table.
    Contact,
    /// `between = [A, B]`: a symmetric pair of bodies (`[link.NAME]`).
    Pair,
    /// `between = [ANCHOR, LADING]` and `restrains = "towards_impact" | "away_from_impact"`.
    Directed,
    /// `lading = NAME`: acts on one lading's normal force, no force of its own in the motion.
    Lading,
}

/// What an element contributes to one derivative evaluation.
#[derive(Debug, Clone, Copy)]
pub struct Eval<L> {
    /// Force on the body along +x (N); the anchor feels `−force_n`.
    pub force_n: L,
    /// The part of `force_n` that comes from stored (elastic) energy (N).
    pub elastic_n: L,
    /// Power dissipated by friction (W, >= 0).
    pub friction_w: L,
    /// Power dissipated by dampers (W, >= 0).
    pub damping_w: L,
}

/// The slopes of an element's force: `∂f/∂dx` (N/m) and `∂f/∂dv` (N s/m), the entries an
/// implicit integrator needs (the adaptive method's Jacobian, `kernel::rosenbrock`). Where the
/// force law has a kink (a clamp's edge, a one-sided element engaging) either side's slope will do.
#[derive(Debug, Clone, Copy)]
pub struct Partials<L> {
    pub stiffness_n_per_m: L,
    pub damping_n_s_per_m: L,
}

impl<L: Lane> Partials<L> {
    /// No slope.
    #[inline(always)]
    pub fn zero() -> Self {
        let z = L::splat(0.0);
        Partials { stiffness_n_per_m: z, damping_n_s_per_m: z }
    }
}

impl<L: Lane> Eval<L> {
    /// No force and no power.
    #[inline(always)]
    pub fn zero() -> Self {
        let z = L::splat(0.0);
        Eval { force_n: z, elastic_n: z, friction_w: z, damping_w: z }
    }
}

/// What the study layer knows when it turns an element's parameters into coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Context {
    /// Normal force on this element's friction contact, clamping included (N).
    pub normal_force_n: f64,
    /// `1 / v0`, the friction switching speed's reciprocal (s/m), seed eq. 4.4.
    pub inv_v0_s_per_m: f64,
    /// +1 for `restrains = "towards_impact"`, −1 for `"away_from_impact"`.
    pub sign: f64,
}

/// A per-case output of an element, named after the element in the output columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// `peak_force_<NAME>_n`: the largest |force| the element carried.
    PeakForce,
    /// `broken_<NAME>`: 1 if the element broke during the case, else 0.
    Broken,
    /// `yielded_<NAME>`: 1 if the element was loaded past its yield load (it is loosened), else 0.
    Yielded,
    /// `permanent_stretch_<NAME>_m`: the stretch it keeps once unloaded (m).
    PermanentStretch,
    /// `crushed_depth_<NAME>_m`: the depth it has been crushed by, which it keeps (m).
    CrushedDepth,
    /// `broken_free_<NAME>`: 1 if its fastening let go during the case, else 0.
    BrokenFree,
}

impl Output {
    /// Whether the output is a permanent deformation, accumulated by [`Element::deform`].
    pub fn is_deformation(self) -> bool {
        matches!(self, Output::PermanentStretch | Output::CrushedDepth)
    }
}

/// What a permanent deformation at one state does ([`Element::deform`]).
#[derive(Debug, Clone, Copy)]
pub struct Flow<L> {
    /// The element's coefficients after the flow.
    pub coeffs: [L; COEFFS],
    /// Permanent deformation added (m, >= 0).
    pub permanent_m: L,
    /// Work dissipated in it (J, >= 0).
    pub work_j: L,
}

/// An element kind: a typed front over the common coefficient array.
pub trait Element {
    /// The `kind = "..."` of a `[securement.NAME]` table (or the kind's name in messages).
    const KIND: &'static str;
    const ATTACH: Attach;
    /// Its parameters, in the order of the SI values handed to [`Element::coefficients`].
    const PARAMS: &'static [ParamSpec];

    /// Checks that involve several parameters (SI values): the offending key and the reason.
    fn check(_si: &[f64]) -> Result<(), (&'static str, &'static str)> {
        Ok(())
    }
    /// The per-lane coefficients of one case, from its SI parameter values.
    fn coefficients(si: &[f64], ctx: &Context) -> [f64; COEFFS];
    /// Force and power at relative displacement `dx` and relative speed `dv`.
    fn eval<L: Lane>(c: &Coeffs<L>, dx: L, dv: L) -> Eval<L>;
    /// Energy stored in the element (J).
    fn energy<L: Lane>(c: &Coeffs<L>, dx: L) -> L;
    /// The slopes of [`Element::eval`]'s force at `dx`, `dv`. Default: none (no force).
    #[inline(always)]
    fn partials<L: Lane>(_c: &Coeffs<L>, _dx: L, _dv: L) -> Partials<L> {
        Partials::zero()
    }
    /// What it holds its body with at rest (N), for the stopping rule: a lading's contact's
    /// `μ_s N`. Default: nothing (an element that is not a contact).
    #[inline(always)]
    fn holding_n<L: Lane>(_c: &Coeffs<L>) -> L {
        L::splat(0.0)
    }
    /// Lanes in which the element breaks while carrying `force_n`. Default: it never breaks.
    #[inline(always)]
    fn breaks<L: Lane>(_c: &Coeffs<L>, _force_n: L) -> L::Mask {
        let z = L::splat(0.0);
        z.gt(z)
    }
    /// Its coefficients once broken (it then carries no force).
    #[inline(always)]
    fn broken<L: Lane>(c: &Coeffs<L>) -> Coeffs<L> {
        *c
    }
    /// Its coefficients when the load's direction turns (the reverse impact of the rail impact
    /// test): what restrains one direction restrains the other. Default: unchanged.
    fn reversed(c: &[f64; COEFFS]) -> [f64; COEFFS] {
        *c
    }
    /// Whether it can break at all (so the step loop checks it).
    fn can_break() -> bool {
        false
    }
    /// Whether it can deform permanently (yield, crush), so the step loop calls [`Element::deform`].
    fn can_deform() -> bool {
        false
    }
    /// Its plastic flow at relative displacement `dx` of an accepted state: the coefficients that
    /// take the load it carries as permanent deformation, so that its force at `dx` is unchanged
    /// and its law from then on is the unloading one. Default: none.
    #[inline(always)]
    fn deform<L: Lane>(c: &Coeffs<L>, _dx: L) -> Flow<L> {
        let z = L::splat(0.0);
        Flow { coeffs: *c, permanent_m: z, work_j: z }
    }
    /// What it holds a lading with at the longitudinal balance of the static check (N), in its
    /// restrained direction, from its parameter values (SI) and the friction coefficient the
    /// check uses for the lading (`mu`): a lashing's share of its lashing capacity along the car
    /// and through friction, a blocking's crushing or fastening strength; `None` for an element
    /// the check does not count (friction, links) and `Some(f64::INFINITY)` for a blocking
    /// without a given strength.
    fn static_capacity_n(_si: &[f64], _mu: f64) -> Option<f64> {
        None
    }
    /// The smallest force at which it fails the rail impact test's criterion (N): a lashing's
    /// yield load (else its breaking load), a blocking's crushing force or fastening capacity,
    /// the lesser; `None` where it has none.
    fn failure_load_n(_si: &[f64]) -> Option<f64> {
        None
    }
    /// Its per-case outputs, given its parameter values (SI).
    fn outputs(_si: &[f64]) -> &'static [Output] {
        &[]
    }
    /// Clamping force it adds to a lading's friction contacts (N); see `top_over_lashing`.
    fn clamping_force_n(_si: &[f64]) -> f64 {
        0.0
    }
}

/// Declares the registered kinds: the modules, the [`Kind`](super::Kind) enum and its dispatch.
macro_rules! elements {
    ($($(#[$attr:meta])* $variant:ident => $module:ident :: $ty:ident),* $(,)?) => {
        $($(#[$attr])* pub mod $module;)*

        /// The registered element kinds.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Kind {
            $($(#[$attr])* $variant),*
        }

        impl Kind {
            /// Every kind, in registration order.
            pub const ALL: &'static [Kind] = &[$($(#[$attr])* Kind::$variant),*];

            pub fn name(self) -> &'static str {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::KIND),* }
            }
            pub fn from_name(name: &str) -> Option<Kind> {
                Kind::ALL.iter().copied().find(|k| k.name() == name)
            }
            pub fn attach(self) -> $crate::model::element::Attach {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::ATTACH),* }
            }
            pub fn params(self) -> &'static [$crate::model::param::ParamSpec] {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::PARAMS),* }
            }
            pub fn check(self, si: &[f64]) -> Result<(), (&'static str, &'static str)> {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::check(si)),* }
            }
            pub fn coefficients(self, si: &[f64], ctx: &$crate::model::element::Context) -> [f64; $crate::model::element::COEFFS] {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::coefficients(si, ctx)),* }
            }
            #[inline(always)]
            pub fn eval<L: $crate::model::Lane>(self, c: &$crate::model::element::Coeffs<L>, dx: L, dv: L) -> $crate::model::element::Eval<L> {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::eval(c, dx, dv)),* }
            }
            #[inline(always)]
            pub fn energy<L: $crate::model::Lane>(self, c: &$crate::model::element::Coeffs<L>, dx: L) -> L {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::energy(c, dx)),* }
            }
            #[inline(always)]
            pub fn partials<L: $crate::model::Lane>(self, c: &$crate::model::element::Coeffs<L>, dx: L, dv: L) -> $crate::model::element::Partials<L> {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::partials(c, dx, dv)),* }
            }
            #[inline(always)]
            pub fn holding_n<L: $crate::model::Lane>(self, c: &$crate::model::element::Coeffs<L>) -> L {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::holding_n(c)),* }
            }
            #[inline(always)]
            pub fn breaks<L: $crate::model::Lane>(self, c: &$crate::model::element::Coeffs<L>, force_n: L) -> L::Mask {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::breaks(c, force_n)),* }
            }
            #[inline(always)]
            pub fn broken<L: $crate::model::Lane>(self, c: &$crate::model::element::Coeffs<L>) -> $crate::model::element::Coeffs<L> {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::broken(c)),* }
            }
            pub fn reversed(self, c: &[f64; $crate::model::element::COEFFS]) -> [f64; $crate::model::element::COEFFS] {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::reversed(c)),* }
            }
            pub fn can_deform(self) -> bool {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::can_deform()),* }
            }
            #[inline(always)]
            pub fn deform<L: $crate::model::Lane>(self, c: &$crate::model::element::Coeffs<L>, dx: L) -> $crate::model::element::Flow<L> {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::deform(c, dx)),* }
            }
            pub fn failure_load_n(self, si: &[f64]) -> Option<f64> {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::failure_load_n(si)),* }
            }
            pub fn static_capacity_n(self, si: &[f64], mu: f64) -> Option<f64> {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::static_capacity_n(si, mu)),* }
            }
            pub fn can_break(self) -> bool {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::can_break()),* }
            }
            pub fn outputs(self, si: &[f64]) -> &'static [$crate::model::element::Output] {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::outputs(si)),* }
            }
            pub fn clamping_force_n(self, si: &[f64]) -> f64 {
                match self { $($(#[$attr])* Kind::$variant => <$module::$ty as $crate::model::element::Element>::clamping_force_n(si)),* }
            }
        }
    };
}
pub(crate) use elements;
