//! The interface every kind of coupling between two neighbouring cars implements, and the
//! dispatch over the registered kinds.
//!
//! In: the closing `s = x_k − x_{k+1}` of the coupling between car `k` and car `k + 1` (positive
//! in buff; 0 where the coupling starts, at contact for the impact coupling) and its rate `ṡ`,
//! with the coupling's internal states (a cushioning unit's stroke). Out: the coupler force
//! (compressive positive; car `k` feels `−F`, car `k + 1` feels `+F`) and its parts
//! ([`Coupler`]), the internal states' rates, the force's slopes, the rest condition and what a
//! step's start changes in the coupling's discrete state (latched, loop picked).
//!
//! Each kind is one file behind the [`CouplingLaw`] trait, as each element is behind
//! [`super::element::Element`] (rapier's one joint kind a file): its parameter table
//! ([`ParamSpec`], keys of `[coupler]` and `[coupling.NAME]`), its force in buff, slack and draft,
//! its discrete state, its internal states, its slopes for the implicit method, its rest
//! condition and its outputs. Every kind carries the same per-lane numbers, a [`Coupling`]: a
//! hysteretic spring law ([`GearLaw`]: the draft gears' loop, a buffer's characteristic), the
//! slack, the latched and loaded flags and [`COUPLING_COEFFS`] coefficients of its own, so the
//! batch kernel packs every kind from one field list ([`Coupling::pairs`]). The kernel never
//! learns the kinds: it calls [`CouplingKind`]'s methods, a `match` the compiler resolves per
//! coupling with every arm inlined.
//!
//! Registering a new kind is one line in the `couplings!` list below and one file.
//! Pure: no IO, no allocation.

use super::gear::GearLaw;
use super::gear_surface::GearSurface;
use super::lane::Lane;
use super::param::ParamSpec;

/// Per-lane coefficients a coupling kind carries beside its law.
pub const COUPLING_COEFFS: usize = 8;
/// The most internal states one coupling adds to the state vector.
pub const MAX_STATES: usize = 1;

/// The per-lane numbers of one coupling of one case (or one lane per case), every kind alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coupling<L> {
    /// The kind's hysteretic spring: the draft gears' loop at this coupling's loop speed, or a
    /// buffer pair's characteristic.
    pub law: GearLaw<L>,
    /// Free slack of the coupler (m), >= 0.
    pub slack_m: L,
    /// 1 once latched (carries draft), else 0.
    pub latched: L,
    /// 1 in mode `latching` (latches on first contact), 0 in mode `buff_only`.
    pub latching: L,
    /// 1 once the loop is picked, else 0.
    pub loaded: L,
    /// The kind's own coefficients (its file says which is which).
    pub coeffs: [L; COUPLING_COEFFS],
}

impl<L: Copy> Coupling<L> {
    /// The coupling with every value mapped by `f` (one case splat to lanes, lanes lifted).
    pub fn map<M: Copy>(&self, f: impl Fn(L) -> M) -> Coupling<M> {
        Coupling {
            law: self.law.map(&f),
            slack_m: f(self.slack_m),
            latched: f(self.latched),
            latching: f(self.latching),
            loaded: f(self.loaded),
            coeffs: self.coeffs.map(&f),
        }
    }

    /// Each lane value, in one fixed order, paired with `o`'s (packing lanes).
    pub fn pairs<M: Copy>(&mut self, o: &Coupling<M>, f: &mut impl FnMut(&mut L, M)) {
        self.law.pairs(&o.law, f);
        f(&mut self.slack_m, o.slack_m);
        f(&mut self.latched, o.latched);
        f(&mut self.latching, o.latching);
        f(&mut self.loaded, o.loaded);
        for (v, &x) in self.coeffs.iter_mut().zip(&o.coeffs) {
            f(v, x);
        }
    }
}

impl<L: Lane> Coupling<L> {
    /// The seed's coupling: buff only, its loop `law` picked, no slack.
    pub fn buff_only(law: GearLaw<L>) -> Self {
        let (z, one) = (L::splat(0.0), L::splat(1.0));
        Coupling { law, slack_m: z, latched: z, latching: z, loaded: one, coeffs: [z; COUPLING_COEFFS] }
    }
}

/// Coupler quantities of one coupling in one derivative evaluation, every kind alike.
#[derive(Debug, Clone, Copy)]
pub struct Coupler<L> {
    /// Buff travel of one draft gear or buffer (m): `s/2` for two in series (seed eq. 4.2).
    pub travel_m: L,
    /// Closing speed of the cars, `ṡ` (m/s), eq. 4.3.
    pub closing_speed_m_s: L,
    /// Coupler force (N, compressive positive): the buff force minus the draft force.
    pub force_n: L,
    /// The buff part of it (N, >= 0).
    pub buff_force_n: L,
    /// Draft travel of one gear (or the screw coupling's stretch), where it carries draft (m).
    pub draft_travel_m: L,
    /// The draft force (N, >= 0; the coupler pulls with it).
    pub draft_force_n: L,
}

impl<L: Lane> Coupler<L> {
    /// No travel, no force.
    #[inline(always)]
    pub fn zero() -> Self {
        let z = L::splat(0.0);
        Coupler { travel_m: z, closing_speed_m_s: z, force_n: z, buff_force_n: z, draft_travel_m: z, draft_force_n: z }
    }

    /// `a` in the lanes of `mask`, `b` elsewhere, field by field.
    #[inline(always)]
    pub fn select(mask: L::Mask, a: &Self, b: &Self) -> Self {
        let s = |x: L, y: L| L::select(mask, x, y);
        Coupler {
            travel_m: s(a.travel_m, b.travel_m),
            closing_speed_m_s: s(a.closing_speed_m_s, b.closing_speed_m_s),
            force_n: s(a.force_n, b.force_n),
            buff_force_n: s(a.buff_force_n, b.buff_force_n),
            draft_travel_m: s(a.draft_travel_m, b.draft_travel_m),
            draft_force_n: s(a.draft_force_n, b.draft_force_n),
        }
    }
}

/// What the study layer hands a kind when it turns its parameters into a [`Coupling`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Build<'a> {
    /// The draft-gear loop at this coupling's loop speed (the impact coupling's; others pick
    /// theirs at onset when the kind has draft gears).
    pub gear: &'a GearLaw<f64>,
    /// The coupler's free slack (m).
    pub slack_m: f64,
    /// Whether the coupler is in mode `latching`.
    pub latching: bool,
    /// Whether this is the impact coupling (the cars meet at it; the others are coupled).
    pub impact: bool,
}

/// A coupling kind: a typed front over the common [`Coupling`].
pub trait CouplingLaw {
    /// The `kind = "..."` of `[coupler]` and `[coupling.NAME]`.
    const KIND: &'static str;
    /// Its own parameters (keys of `[coupler]` / `[coupling.NAME]`), in the order of the SI
    /// values handed to [`CouplingLaw::coupling`].
    const PARAMS: &'static [ParamSpec];
    /// Internal states it adds to the state vector (<= [`MAX_STATES`]).
    const STATES: usize = 0;
    /// The output name stem of each internal state's maximum (`max_unit_stroke` makes
    /// `max_unit_stroke_<i>_m`).
    const STATE_OUTPUTS: &'static [&'static str] = &[];
    /// Whether the adaptive method can integrate it (its slopes are complete).
    const IMPLICIT: bool = true;

    /// Checks that involve several parameters (SI values): the offending key and the reason.
    fn check(_si: &[f64]) -> Result<(), (&'static str, &'static str)> {
        Ok(())
    }
    /// Checks its values against the coupler's slack (m) for a coupling coupled before the
    /// impact: the offending key and the reason.
    fn check_slack(_si: &[f64], _slack_m: f64) -> Option<(&'static str, &'static str)> {
        None
    }
    /// The coupling of one case from its SI parameter values.
    fn coupling(si: &[f64], b: &Build) -> Coupling<f64>;
    /// The closing at which the coupling starts when it is coupled before the impact (m): 0
    /// (bunched), or where a pretension balances (a screw coupling).
    fn coupled_closing_m(_c: &Coupling<f64>) -> f64 {
        0.0
    }
    /// The coupler quantities at closing `s`, rate `ṡ` and internal states `z`.
    fn force<L: Lane>(c: &Coupling<L>, s: L, ds: L, z: &[L]) -> Coupler<L>;
    /// The internal states' rates, given the quantities `q` of the same evaluation.
    #[inline(always)]
    fn rates<L: Lane>(_c: &Coupling<L>, _q: &Coupler<L>, _z: &[L], _dz: &mut [L]) {}
    /// `∂F/∂s` (N/m) and `∂F/∂ṡ` (N s/m) of [`CouplingLaw::force`]'s force.
    fn partials<L: Lane>(c: &Coupling<L>, s: L, ds: L) -> (L, L);
    /// At a step's start, in the `running` lanes: its discrete state (latching, picking its
    /// loop from `surface` at its closing speed, setting `extrapolated` where that speed lies
    /// outside the tested loops). Returns whether its law changed in some lane.
    #[inline(always)]
    fn start_step<L: Lane>(
        _c: &mut Coupling<L>,
        _surface: &GearSurface<L>,
        _s: L,
        _ds: L,
        _running: L::Mask,
        _extrapolated: &mut L,
    ) -> bool {
        false
    }
    /// Whether it is at rest (nothing in it would move the cars again), given `q` and `z`.
    fn at_rest<L: Lane>(c: &Coupling<L>, q: &Coupler<L>, z: &[L], rest_speed_m_s: L) -> L::Mask;
    /// The buff travel (m) at an extreme closing `s_max` inside a step, and the draft travel
    /// where some lane carries draft, at the extreme opening `o_max()` (`−s_min`, computed only
    /// when asked), for the adaptive method's extremes.
    fn travels<L: Lane>(c: &Coupling<L>, s_max: L, o_max: impl FnOnce() -> L) -> (L, Option<L>);
    /// The travel past which it is solid (m), for `gear_solid`.
    fn solid_travel_m(c: &Coupling<f64>) -> f64 {
        c.law.solid_travel_m
    }
}

/// Declares the registered kinds: the modules, the [`CouplingKind`] enum and its dispatch.
macro_rules! couplings {
    ($($(#[$attr:meta])* $variant:ident => $module:ident :: $ty:ident),* $(,)?) => {
        $($(#[$attr])* pub mod $module;)*

        /// The registered coupling kinds.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub enum CouplingKind {
            #[default]
            $($(#[$attr])* $variant),*
        }

        impl CouplingKind {
            /// Every kind, in registration order.
            pub const ALL: &'static [CouplingKind] = &[$($(#[$attr])* CouplingKind::$variant),*];

            pub fn name(self) -> &'static str {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::KIND),* }
            }
            pub fn from_name(name: &str) -> Option<CouplingKind> {
                CouplingKind::ALL.iter().copied().find(|k| k.name() == name)
            }
            pub fn params(self) -> &'static [ParamSpec] {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::PARAMS),* }
            }
            #[inline(always)]
            pub fn states(self) -> usize {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::STATES),* }
            }
            pub fn state_outputs(self) -> &'static [&'static str] {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::STATE_OUTPUTS),* }
            }
            pub fn implicit(self) -> bool {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::IMPLICIT),* }
            }
            pub fn check(self, si: &[f64]) -> Result<(), (&'static str, &'static str)> {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::check(si)),* }
            }
            pub fn check_slack(self, si: &[f64], slack_m: f64) -> Option<(&'static str, &'static str)> {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::check_slack(si, slack_m)),* }
            }
            pub fn coupling(self, si: &[f64], b: &Build) -> Coupling<f64> {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::coupling(si, b)),* }
            }
            pub fn coupled_closing_m(self, c: &Coupling<f64>) -> f64 {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::coupled_closing_m(c)),* }
            }
            #[inline(always)]
            pub fn force<L: Lane>(self, c: &Coupling<L>, s: L, ds: L, z: &[L]) -> Coupler<L> {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::force(c, s, ds, z)),* }
            }
            #[inline(always)]
            pub fn rates<L: Lane>(self, c: &Coupling<L>, q: &Coupler<L>, z: &[L], dz: &mut [L]) {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::rates(c, q, z, dz)),* }
            }
            #[inline(always)]
            pub fn partials<L: Lane>(self, c: &Coupling<L>, s: L, ds: L) -> (L, L) {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::partials(c, s, ds)),* }
            }
            #[inline(always)]
            pub fn start_step<L: Lane>(
                self,
                c: &mut Coupling<L>,
                surface: &GearSurface<L>,
                s: L,
                ds: L,
                running: L::Mask,
                extrapolated: &mut L,
            ) -> bool {
                match self {
                    $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::start_step(c, surface, s, ds, running, extrapolated)),*
                }
            }
            #[inline(always)]
            pub fn at_rest<L: Lane>(self, c: &Coupling<L>, q: &Coupler<L>, z: &[L], rest_speed_m_s: L) -> L::Mask {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::at_rest(c, q, z, rest_speed_m_s)),* }
            }
            #[inline(always)]
            pub fn travels<L: Lane>(self, c: &Coupling<L>, s_max: L, o_max: impl FnOnce() -> L) -> (L, Option<L>) {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::travels(c, s_max, o_max)),* }
            }
            pub fn solid_travel_m(self, c: &Coupling<f64>) -> f64 {
                match self { $($(#[$attr])* CouplingKind::$variant => <$module::$ty as CouplingLaw>::solid_travel_m(c)),* }
            }
        }
    };
}

// The registered coupling kinds: `Variant => file::Type`. A new kind is one more line here.
couplings! {
    Aar => aar::AarCoupler,
    Buffers => buffers::SideBuffers,
    Cushioning => cushioning::Cushioning,
    // A toy kind of the unit tests, proving `docs/architecture.md`'s list complete.
    #[cfg(test)]
    ToyLinear => toy_linear::ToyLinear,
}
