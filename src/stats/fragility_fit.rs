//! Lognormal fragility function fitted by maximum likelihood to per-case 0/1 outcomes.
//!
//! What flows through: for every simulated impact case its impact speed (km/h, > 0) and whether the
//! response exceeded its limit come in, one case at a time ([`fit_fragility`]) or as counts of the
//! cases at each speed ([`fit_grouped`], the same likelihood with cases at equal speeds summed:
//! how a run too large to hold case by case fits speeds rounded to a fine grid); out goes the fragility P(exceed | v) = Φ(ln(v/θ)/β)
//! as the median θ (km/h) and the logarithmic standard deviation β (dimensionless), each with a
//! profile-likelihood interval, or the reason why the data cannot identify it. No IO.
//!
//! Model (Baker 2015, "Efficient analytical fragility function fitting using dynamic structural
//! analysis", Earthquake Spectra 31(1) 579–599, the MLE of eq. 11 with one Bernoulli trial per case):
//! ℓ(θ, β) = Σ_i y_i ln Φ(η_i) + (1 − y_i) ln Φ(−η_i), η_i = ln(v_i/θ)/β. This is a probit GLM in
//! x = ln v; with the covariate centred, η = α + b·(x − x̄), so b = 1/β and ln θ = x̄ − α/b. It is
//! maximised by Fisher scoring (IRLS) in (α, b) with step halving; the probit log-likelihood is concave
//! in (α, b), so this reaches the unique MLE whenever one exists (with one covariate: whenever the
//! outcomes overlap in speed; Albert & Anderson 1984, Biometrika 71(1) 1–10, whose existence conditions
//! hold for probit as for logit). ln Φ and φ/Φ are taken
//! in forms that stay finite in the far tails (asymptotic series below t = −35), so ℓ never sees ln 0.
//!
//! Intervals by profile likelihood: the set of θ (resp. β) with 2(ℓ̂ − ℓ_p) <= χ²₁(level), ℓ_p the
//! maximum of ℓ over the other parameter (b > 0 kept), each end found by stepping out from the MLE
//! until the deviance exceeds the quantile and then Illinois regula falsi. An end is infinite (θ high,
//! β high) or zero (θ low) when the data do not bound it: the profile of θ tends to the no-speed-effect
//! likelihood (or n ln ½) as θ → 0 or ∞, that of β to the no-speed-effect likelihood as β → ∞.

use statrs::distribution::{ChiSquared, Continuous, ContinuousCDF, Normal};

#[cfg(test)]
mod tests;

/// Fewest cases accepted for a two-parameter fit.
pub const MIN_CASES: usize = 5;
/// Fewest exceedances, and fewest cases that do not exceed, a reported fit rests on
/// ([`check_outcomes`]).
pub const MIN_OUTCOMES: usize = 5;

/// Fitted lognormal fragility P(exceed | v) = Φ(ln(v/θ)/β).
#[derive(Debug, Clone, PartialEq)]
pub struct FragilityFit {
    /// θ, the speed with 50 % probability of exceedance (km/h).
    pub median_kmh: f64,
    /// β, the standard deviation of ln(capacity speed) (dimensionless).
    pub beta: f64,
    /// Profile-likelihood interval of θ at the requested level (km/h); 0 if unbounded below.
    pub median_low_kmh: f64,
    /// Upper end (km/h); +∞ if unbounded.
    pub median_high_kmh: f64,
    /// Profile-likelihood interval of β; `beta_high` is +∞ if the data do not exclude "no speed effect".
    pub beta_low: f64,
    pub beta_high: f64,
    /// Cases and exceedances used.
    pub n: usize,
    pub n_exceed: usize,
    /// ℓ at the MLE (natural log).
    pub log_likelihood: f64,
}

/// Why no fragility can be fitted (data that cannot identify θ and β, or invalid input).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Unidentifiable {
    /// `speed_kmh` and `exceeded` differ in length.
    #[error("fragility fit: {speeds} speeds but {outcomes} outcomes")]
    LengthMismatch { speeds: usize, outcomes: usize },
    /// A speed is not finite and > 0.
    #[error("fragility fit: speed {speed_kmh} km/h of case {index} is not a finite value > 0")]
    InvalidSpeed { index: usize, speed_kmh: f64 },
    /// Confidence level outside (0, 1).
    #[error("fragility fit: confidence level {level} is outside (0, 1)")]
    InvalidLevel { level: f64 },
    /// No case at all (every case undecided at the threshold, say): nothing to fit, and nothing
    /// said of θ.
    #[error("no case is decided at this threshold (none ran to an answer there): nothing to fit a fragility to")]
    NoCases,
    /// No case exceeded: θ lies above every tested speed.
    #[error("no exceedances in {n} cases: the fragility median lies above every simulated speed and cannot be fitted")]
    NoExceedance { n: usize },
    /// Every case exceeded: θ lies below every tested speed.
    #[error("all {n} cases exceed: the fragility median lies below every simulated speed and cannot be fitted")]
    AllExceed { n: usize },
    /// Fewer than [`MIN_CASES`] cases.
    #[error("only {n} cases: at least {min} are needed to fit a fragility median and β")]
    TooFewCases { n: usize, min: usize },
    /// All cases at one speed: β cannot be told apart.
    #[error("all cases are at {speed_kmh} km/h: β cannot be identified without a spread of speeds")]
    NoSpeedSpread { speed_kmh: f64 },
    /// Every non-exceeding case is at or below every exceeding one: β → 0, no MLE.
    #[error(
        "outcomes are perfectly separated by speed (no case exceeds at or below {max_not_exceeded_kmh:.3} km/h, \
         every case exceeds from {min_exceeded_kmh:.3} km/h): β → 0 and the maximum-likelihood fit does not exist"
    )]
    Separated { max_not_exceeded_kmh: f64, min_exceeded_kmh: f64 },
    /// Exceedances are not more frequent at higher speeds (fitted 1/β <= 0).
    #[error("exceedances are not more frequent at higher speeds: no increasing lognormal fragility fits the data")]
    Decreasing,
    /// Fewer than [`MIN_OUTCOMES`] exceedances or non-exceedances: θ and β rest on a handful of
    /// cases.
    #[error("only {n_exceed} of {n} cases exceed and {n_below} do not: at least {min} of each are needed to identify a fragility median and β")]
    TooFewOutcomes { n: usize, n_exceed: usize, n_below: usize, min: usize },
    /// The interval of θ reaches outside the simulated speeds: the data do not place the median.
    #[error("the {level_pct} % interval of the median, [{low_kmh:.3}, {high_kmh:.3}] km/h (fit θ = {median_kmh:.3} km/h), is not inside the simulated speeds {speed_low_kmh:.3}-{speed_high_kmh:.3} km/h: the cases do not locate the median")]
    MedianNotBounded {
        median_kmh: f64,
        low_kmh: f64,
        high_kmh: f64,
        speed_low_kmh: f64,
        speed_high_kmh: f64,
        level_pct: f64,
    },
    /// Fisher scoring did not converge (should not happen with overlapping outcomes).
    #[error("fragility fit: the likelihood maximisation did not converge")]
    NoConvergence,
}

/// φ(t)/Φ(t); below t = −35 by the asymptotic series Φ(t) ≈ φ(t)/|t|·(1 − t⁻² + 3t⁻⁴ − 15t⁻⁶).
fn hazard(t: f64) -> f64 {
    if t > -35.0 {
        let n = Normal::standard();
        n.pdf(t) / n.cdf(t)
    } else {
        let s = 1.0 / (t * t);
        -t / (1.0 - s + 3.0 * s * s - 15.0 * s * s * s)
    }
}

/// (ln Φ(η), ln Φ(−η), φ(η)/Φ(η), φ(η)/Φ(−η)) from one tail evaluation at −|η|; finite for every
/// finite η (ln Φ below −35 as ln φ − ln(φ/Φ) with the asymptotic series), so ℓ never takes ln 0.
fn tails(eta: f64) -> [f64; 4] {
    let t = -eta.abs();
    let (small, ln_small, h_small, pdf) = if t > -35.0 {
        let n = Normal::standard();
        let (c, d) = (n.cdf(t), n.pdf(t));
        (c, c.ln(), d / c, d)
    } else {
        let (h, ln_d) = (hazard(t), Normal::standard().ln_pdf(t));
        (0.0, ln_d - h.ln(), h, ln_d.exp())
    };
    let (ln_big, h_big) = ((-small).ln_1p(), pdf / (1.0 - small));
    if eta >= 0.0 {
        [ln_big, ln_small, h_big, h_small]
    } else {
        [ln_small, ln_big, h_small, h_big]
    }
}

/// ℓ, score (∂/∂α, ∂/∂b) and Fisher information at (α, b) for η = α + b x.
#[derive(Debug, Clone, Copy)]
struct Sums {
    ll: f64,
    g: [f64; 2],
    info: [f64; 3], // I_αα, I_αb, I_bb
}

/// The cases at one impact speed: how many exceeded the limit and how many did not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedGroup {
    pub speed_kmh: f64,
    pub exceeded: u64,
    pub not_exceeded: u64,
}

/// Groups with the covariate centred: x_g = ln v_g − x̄, with `k1` cases exceeding and `k0` not
/// (one case per group: exactly the per-case sums, since `1·a + 0·b = a` in floating point).
struct Cases {
    x: Vec<f64>,
    k1: Vec<f64>,
    k0: Vec<f64>,
    /// Cases in all (for the b → 0 boundary of the θ profile).
    n: usize,
}

impl Cases {
    fn sums(&self, alpha: f64, b: f64) -> Sums {
        let mut s = Sums { ll: 0.0, g: [0.0; 2], info: [0.0; 3] };
        for ((&x, &k1), &k0) in self.x.iter().zip(&self.k1).zip(&self.k0) {
            let [ln_up, ln_down, h_up, h_down] = tails(alpha + b * x);
            let ll = k1 * ln_up + k0 * ln_down;
            let score = k1 * h_up - k0 * h_down;
            let w = (k1 + k0) * h_up * h_down; // φ²/(Φ(η)Φ(−η)), the probit IRLS weight
            s.ll += ll;
            s.g[0] += score;
            s.g[1] += score * x;
            s.info[0] += w;
            s.info[1] += w * x;
            s.info[2] += w * x * x;
        }
        s
    }

    /// MLE (α̂, b̂) by Fisher scoring with step halving, from the no-speed-effect fit.
    fn mle(&self, p_bar: f64) -> Option<(f64, f64, Sums)> {
        let (mut alpha, mut b) = (Normal::standard().inverse_cdf(p_bar), 0.0);
        let mut cur = self.sums(alpha, b);
        let mut dec = f64::INFINITY;
        for _ in 0..200 {
            let [i00, i01, i11] = cur.info;
            let det = i00 * i11 - i01 * i01;
            if det.is_nan() || det <= 0.0 {
                return None;
            }
            let da = (i11 * cur.g[0] - i01 * cur.g[1]) / det;
            let db = (i00 * cur.g[1] - i01 * cur.g[0]) / det;
            dec = cur.g[0] * da + cur.g[1] * db;
            if dec < 1e-20 * (1.0 + cur.ll.abs()) {
                break;
            }
            // No ascent left at machine precision: this is the maximum.
            let Some((h, next)) = ascend(cur.ll, |h| self.sums(alpha + h * da, b + h * db)) else { break };
            (alpha, b, cur) = (alpha + h * da, b + h * db, next);
        }
        (dec < 1e-10).then_some((alpha, b, cur))
    }

    /// max over α of ℓ(α, b) (the profile for β = 1/b), by 1-D Fisher scoring from `alpha`;
    /// returns (ℓ_p, α at the maximum).
    fn profile_given_b(&self, b: f64, mut alpha: f64) -> (f64, f64) {
        let mut cur = self.sums(alpha, b);
        for _ in 0..100 {
            let d = cur.g[0] / cur.info[0];
            let gain = cur.g[0] * d;
            if gain.is_nan() || gain <= 1e-20 * (1.0 + cur.ll.abs()) {
                break;
            }
            let Some((h, next)) = ascend(cur.ll, |h| self.sums(alpha + h * d, b)) else { break };
            (alpha, cur) = (alpha + h * d, next);
        }
        (cur.ll, alpha)
    }

    /// max over b > 0 of ℓ with ln θ fixed at x̄ + m (the profile for θ): η = b (x − m); at the b → 0
    /// boundary ℓ = n ln ½. Returns (ℓ_p, b at the unconstrained maximum).
    fn profile_given_m(&self, m: f64, mut b: f64) -> (f64, f64) {
        let at = |b: f64| self.sums(-b * m, b);
        let mut cur = at(b);
        for _ in 0..100 {
            let g = cur.g[1] - m * cur.g[0];
            let info = cur.info[2] - 2.0 * m * cur.info[1] + m * m * cur.info[0];
            let d = g / info;
            let gain = g * d;
            if gain.is_nan() || gain <= 1e-20 * (1.0 + cur.ll.abs()) {
                break;
            }
            let Some((h, next)) = ascend(cur.ll, |h| at(b + h * d)) else { break };
            (b, cur) = (b + h * d, next);
        }
        (if b > 0.0 { cur.ll } else { self.n as f64 * 0.5f64.ln() }, b)
    }
}

/// Step-halving line search: the largest h in {1, ½, ¼, ...} with ℓ(h) >= ℓ(0) up to rounding of the
/// sum (1e-13 relative, so that the full step is taken near the maximum, where ℓ is flat to rounding);
/// `None` below 1e-18.
fn ascend(ll0: f64, mut at: impl FnMut(f64) -> Sums) -> Option<(f64, Sums)> {
    let floor = ll0 - 1e-13 * (1.0 + ll0.abs());
    let mut h = 1.0;
    while h > 1e-18 {
        let s = at(h);
        if s.ll >= floor {
            return Some((h, s));
        }
        h *= 0.5;
    }
    None
}

/// Where f crosses 0 going from x0 (f(x0) < 0) in direction `dir`: steps h, 2h, 4h, ... until f > 0,
/// then Illinois regula falsi on the bracket. `None` if no crossing within 2⁸⁰ h.
fn crossing(f: &mut impl FnMut(f64) -> f64, x0: f64, h: f64, dir: f64) -> Option<f64> {
    let (mut lo, mut f_lo, mut step) = (x0, f(x0), h);
    for _ in 0..80 {
        let x = x0 + dir * step;
        let fx = f(x);
        if fx > 0.0 {
            return Some(illinois(f, (lo, f_lo), (x, fx)));
        }
        (lo, f_lo, step) = (x, fx, 2.0 * step);
    }
    None
}

/// Illinois (modified regula falsi) root of f on a bracket with f(a) < 0 < f(b).
fn illinois(f: &mut impl FnMut(f64) -> f64, (mut a, mut fa): (f64, f64), (mut b, mut fb): (f64, f64)) -> f64 {
    let mut side = 0;
    for _ in 0..200 {
        let c = (a * fb - b * fa) / (fb - fa);
        if (b - a).abs() <= 1e-11 * (1.0 + c.abs()) {
            return c;
        }
        let fc = f(c);
        if fc == 0.0 {
            return c;
        } else if fc > 0.0 {
            (b, fb) = (c, fc);
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            (a, fa) = (c, fc);
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (a + b)
}

/// The rule a fragility must meet to be reported, in two parts: it rests on at least
/// [`MIN_OUTCOMES`] exceedances and as many cases that do not exceed ([`check_outcomes`], before
/// the fit; none or all exceeding are [`fit_grouped`]'s own reasons), and the profile interval of
/// θ lies inside the speeds the cases span ([`check_median`], after it). A fit that fails it is
/// left out with the reason: its θ is an extrapolation the data do not pin down.
pub fn check_outcomes(n: usize, n_exceed: usize) -> Result<(), Unidentifiable> {
    let n_below = n - n_exceed;
    if n_exceed > 0 && n_below > 0 && (n_exceed < MIN_OUTCOMES || n_below < MIN_OUTCOMES) {
        return Err(Unidentifiable::TooFewOutcomes { n, n_exceed, n_below, min: MIN_OUTCOMES });
    }
    Ok(())
}

/// The second part of the rule of [`check_outcomes`]: the interval of θ of `fit` (at `level`)
/// inside `[speed_low_kmh, speed_high_kmh]`.
pub fn check_median(
    fit: &FragilityFit,
    speed_low_kmh: f64,
    speed_high_kmh: f64,
    level: f64,
) -> Result<(), Unidentifiable> {
    if !(fit.median_low_kmh >= speed_low_kmh && fit.median_high_kmh <= speed_high_kmh) {
        return Err(Unidentifiable::MedianNotBounded {
            median_kmh: fit.median_kmh,
            low_kmh: fit.median_low_kmh,
            high_kmh: fit.median_high_kmh,
            speed_low_kmh,
            speed_high_kmh,
            level_pct: 100.0 * level,
        });
    }
    Ok(())
}

/// Checks the input and returns the reason it cannot identify a fragility, if any.
fn check(groups: &[SpeedGroup], level: f64) -> Result<(), Unidentifiable> {
    if !(level > 0.0 && level < 1.0) {
        return Err(Unidentifiable::InvalidLevel { level });
    }
    if let Some((index, g)) = groups.iter().enumerate().find(|(_, g)| !(g.speed_kmh.is_finite() && g.speed_kmh > 0.0)) {
        return Err(Unidentifiable::InvalidSpeed { index, speed_kmh: g.speed_kmh });
    }
    let n = groups.iter().map(|g| g.exceeded + g.not_exceeded).sum::<u64>() as usize;
    let n_exceed = groups.iter().map(|g| g.exceeded).sum::<u64>() as usize;
    // Too few cases first: "no exceedance in 3 cases" would place θ above every speed on 3 cases.
    if n == 0 {
        return Err(Unidentifiable::NoCases);
    }
    if n < MIN_CASES {
        return Err(Unidentifiable::TooFewCases { n, min: MIN_CASES });
    }
    if n_exceed == 0 {
        return Err(Unidentifiable::NoExceedance { n });
    }
    if n_exceed == n {
        return Err(Unidentifiable::AllExceed { n });
    }
    if groups.iter().all(|g| g.speed_kmh == groups[0].speed_kmh) {
        return Err(Unidentifiable::NoSpeedSpread { speed_kmh: groups[0].speed_kmh });
    }
    let range = |pick: fn(&SpeedGroup) -> bool| {
        groups
            .iter()
            .filter(|g| pick(g))
            .fold((f64::INFINITY, 0.0_f64), |(lo, hi), g| (lo.min(g.speed_kmh), hi.max(g.speed_kmh)))
    };
    let (min_1, max_1) = range(|g| g.exceeded > 0);
    let (min_0, max_0) = range(|g| g.not_exceeded > 0);
    if max_0 <= min_1 {
        return Err(Unidentifiable::Separated { max_not_exceeded_kmh: max_0, min_exceeded_kmh: min_1 });
    }
    if min_0 >= max_1 {
        return Err(Unidentifiable::Decreasing);
    }
    Ok(())
}

/// Fits P(exceed | v) = Φ(ln(v/θ)/β) to per-case speeds (km/h) and outcomes by maximum likelihood,
/// with profile-likelihood intervals at confidence `level` (e.g. 0.95). See the module doc.
pub fn fit_fragility(speed_kmh: &[f64], exceeded: &[bool], level: f64) -> Result<FragilityFit, Unidentifiable> {
    if speed_kmh.len() != exceeded.len() {
        return Err(Unidentifiable::LengthMismatch { speeds: speed_kmh.len(), outcomes: exceeded.len() });
    }
    let groups: Vec<SpeedGroup> = speed_kmh
        .iter()
        .zip(exceeded)
        .map(|(&v, &e)| SpeedGroup { speed_kmh: v, exceeded: e as u64, not_exceeded: !e as u64 })
        .collect();
    fit_grouped(&groups, level)
}

/// [`fit_fragility`] on counts of cases at each speed (groups without cases are ignored): the
/// binomial likelihood Σ_g k1_g ln Φ(η_g) + k0_g ln Φ(−η_g).
pub fn fit_grouped(groups: &[SpeedGroup], level: f64) -> Result<FragilityFit, Unidentifiable> {
    let groups: Vec<SpeedGroup> = groups.iter().filter(|g| g.exceeded + g.not_exceeded > 0).copied().collect();
    check(&groups, level)?;
    let weight = |g: &SpeedGroup| (g.exceeded + g.not_exceeded) as f64;
    let n = groups.iter().map(|g| g.exceeded + g.not_exceeded).sum::<u64>() as usize;
    let n_exceed = groups.iter().map(|g| g.exceeded).sum::<u64>() as usize;
    let ln_v: Vec<f64> = groups.iter().map(|g| g.speed_kmh.ln()).collect();
    let x_mean = ln_v.iter().zip(&groups).map(|(x, g)| weight(g) * x).sum::<f64>() / n as f64;
    let cases = Cases {
        x: ln_v.iter().map(|x| x - x_mean).collect(),
        k1: groups.iter().map(|g| g.exceeded as f64).collect(),
        k0: groups.iter().map(|g| g.not_exceeded as f64).collect(),
        n,
    };
    let p_bar = n_exceed as f64 / n as f64;
    let (alpha, b, at_mle) = cases.mle(p_bar).ok_or(Unidentifiable::NoConvergence)?;
    if b <= 0.0 {
        return Err(Unidentifiable::Decreasing);
    }
    let ll_max = at_mle.ll;
    let m_hat = -alpha / b;
    let q = ChiSquared::new(1.0).expect("1 degree of freedom").inverse_cdf(level);
    // Standard errors from the inverse Fisher information set the first search steps.
    let [i00, i01, i11] = at_mle.info;
    let det = i00 * i11 - i01 * i01;
    let (var_a, cov_ab, var_b) = (i11 / det, -i01 / det, i00 / det);
    let var_m = (var_a - 2.0 * m_hat * cov_ab + m_hat * m_hat * var_b) / (b * b);
    let step = |var: f64, scale: f64| if var.is_finite() && var > 0.0 { var.sqrt().clamp(1e-6, 10.0) } else { scale };
    let ll_null = n_exceed as f64 * p_bar.ln() + (n - n_exceed) as f64 * (1.0 - p_bar).ln();
    let ll_half = n as f64 * 0.5f64.ln();

    // Each deviance evaluation starts its inner maximisation where the previous one ended.
    let mut b_warm = b;
    let mut dev_m = |m: f64| {
        let (ll, b_opt) = cases.profile_given_m(m, if b_warm > 0.0 { b_warm } else { b });
        b_warm = b_opt;
        2.0 * (ll_max - ll) - q
    };
    let bounded = |limit: f64| 2.0 * (ll_max - limit) > q;
    let h_m = step(var_m, 0.1);
    let (lim_up, lim_down) = if p_bar <= 0.5 { (ll_null, ll_half) } else { (ll_half, ll_null) };
    let m_high = if bounded(lim_up) { crossing(&mut dev_m, m_hat, h_m, 1.0) } else { None };
    let m_low = if bounded(lim_down) { crossing(&mut dev_m, m_hat, h_m, -1.0) } else { None };

    let mut m_warm = m_hat;
    let mut dev_t = |t: f64| {
        let bt = t.exp();
        let (ll, alpha) = cases.profile_given_b(bt, -bt * m_warm);
        m_warm = -alpha / bt;
        2.0 * (ll_max - ll) - q
    };
    let h_t = step(var_b / (b * b), 0.1);
    let t_high = crossing(&mut dev_t, b.ln(), h_t, 1.0);
    let t_low = if bounded(ll_null) { crossing(&mut dev_t, b.ln(), h_t, -1.0) } else { None };

    Ok(FragilityFit {
        median_kmh: (x_mean + m_hat).exp(),
        beta: 1.0 / b,
        median_low_kmh: m_low.map_or(0.0, |m| (x_mean + m).exp()),
        median_high_kmh: m_high.map_or(f64::INFINITY, |m| (x_mean + m).exp()),
        beta_low: t_high.map_or(0.0, |t| (-t).exp()),
        beta_high: t_low.map_or(f64::INFINITY, |t| (-t).exp()),
        n,
        n_exceed,
        log_likelihood: ll_max,
    })
}
