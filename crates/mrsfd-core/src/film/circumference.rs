//! One damper's film: the load per unit arc integrated over the squeezed half circle, split at the core border (docs/theory/film.md §7–§9).

use super::*;
use super::{flow_law::*, rules::*};
use crate::error::{MrsfdError, Result};
use crate::model::{FilmModel, Model, VACUUM_PERMEABILITY};
use crate::roots::falling_zero;
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::{Arc, OnceLock};

/// One damper's film, ready to evaluate (geometry, oil and quadrature rules).
#[derive(Debug, Clone)]
pub struct Film {
    radius: f64,
    length: f64,
    clearance: f64,
    viscosity: f64,
    core_viscosity: f64,
    /// k_y (k_B μ_0 μ_MR)^{n_y}: τ_y = this · (I/h)^{n_y}.
    yield_scale: f64,
    yield_exponent: f64,
    law: FlowLawKind,
    quadrature: FilmQuadrature,
    /// The rules of each level of the eccentricity ladder, fetched on first use.
    rules: [OnceLock<Arc<Rules>>; RULE_LEVELS],
}

/// Which side of the velocity direction the arc end lies on.
#[derive(Clone, Copy)]
pub(super) enum ArcEnd {
    Trailing,
    Leading,
}

impl Film {
    /// The film of `model`'s damper. Returns None for models without a film (no film, rigid).
    pub fn new(model: &Model, quadrature: FilmQuadrature) -> Result<Option<Self>> {
        quadrature.validate()?;
        let f = &model.fluid;
        let eps = f.viscosity_pa_s / f.core_viscosity_pa_s;
        let law = match model.damper.film_model {
            FilmModel::Biviscous => FlowLawKind::Biviscous(Biviscous::new(eps)),
            FilmModel::Newtonian => FlowLawKind::Newtonian(Newtonian),
            FilmModel::Bingham => FlowLawKind::Bingham(Bingham::new()),
            FilmModel::NoFilm | FilmModel::Rigid => return Ok(None),
        };
        let field = f.damper_design_parameter * VACUUM_PERMEABILITY * f.relative_permeability;
        Ok(Some(Film {
            radius: 0.5 * model.damper.gap_diameter_m,
            length: model.damper.length_m,
            clearance: model.damper.clearance_m,
            viscosity: f.viscosity_pa_s,
            core_viscosity: f.core_viscosity_pa_s,
            yield_scale: f.yield_stress_coefficient_pa * field.powf(f.yield_stress_exponent),
            yield_exponent: f.yield_stress_exponent,
            law,
            quadrature,
            rules: Default::default(),
        }))
    }

    pub fn quadrature(&self) -> FilmQuadrature {
        self.quadrature
    }

    /// The rules for a journal at `eccentricity` = |r|/c. The film's 1/h³ has poles at
    /// ± i arccosh(c/|r|) from the thinnest film, and a Gauss rule's error falls like
    /// exp(−2 n × pole distance / interval): so past 0.1 c the points grow as
    /// (arccosh(10) / arccosh(c/|r|))^GROWTH, in steps of 2^{1/4}. (Measured on random
    /// states: a fixed rule lost six digits between 0.1 c and 0.85 c; the ladder keeps them.)
    fn rules(&self, eccentricity: f64) -> &Rules {
        let level = if eccentricity <= BASE_ECCENTRICITY {
            0
        } else {
            let ratio = (1.0 / BASE_ECCENTRICITY).acosh() / (1.0 / eccentricity).acosh();
            ((4.0 * GROWTH * ratio.log2()).ceil() as usize).min(RULE_LEVELS - 1)
        };
        self.rules[level].get_or_init(|| shared_rules(self.quadrature, level))
    }

    pub fn clearance(&self) -> f64 {
        self.clearance
    }

    /// Knee shear stress τ_C at film thickness h and current I (docs/theory/film.md §4).
    pub fn knee_stress(&self, current: f64, h: f64) -> f64 {
        let tau_y = self.yield_scale * (current.abs() / h).powf(self.yield_exponent);
        match &self.law {
            FlowLawKind::Biviscous(b) => tau_y / (1.0 - b.epsilon),
            _ => tau_y,
        }
    }

    /// Axial load W = ∫₀^{L/2} p dZ at one angle, for film thickness h and squeeze rate q = −ḣ.
    pub fn axial_load(&self, current: f64, h: f64, q: f64) -> f64 {
        if q <= 0.0 {
            return 0.0;
        }
        let base = self.viscosity * self.length.powi(3) / (2.0 * h * h * h);
        let tau_c = self.knee_stress(current, h);
        let a = 6.0 * self.viscosity * q * self.length / (tau_c * h * h);
        let r1 = match &self.law {
            FlowLawKind::Newtonian(l) => l.load_ratios(a).0,
            FlowLawKind::Biviscous(l) if tau_c > 0.0 => l.load_ratios(a).0,
            FlowLawKind::Biviscous(_) => 1.0,
            FlowLawKind::Bingham(l) if tau_c > 0.0 => {
                if a.is_finite() {
                    l.load_ratios(a).0
                } else {
                    1.0
                }
            }
            FlowLawKind::Bingham(_) => 1.0,
        };
        base * q * r1
    }

    /// Force of one damper on the journal at `position` (y_D, z_D) moving at `velocity`.
    pub fn force(&self, current: f64, position: [f64; 2], velocity: [f64; 2]) -> Result<FilmForce> {
        if !position.iter().chain(&velocity).all(|v| v.is_finite()) {
            return Err(MrsfdError::invalid(
                "journal state",
                format!("position {position:?} m, velocity {velocity:?} m/s"),
                "finite numbers",
            ));
        }
        let radius = position[0].hypot(position[1]);
        if radius >= self.clearance {
            return Err(MrsfdError::Contact {
                time_s: f64::NAN,
                y_d_m: position[0],
                z_d_m: position[1],
                radius_m: radius,
                clearance_m: self.clearance,
            });
        }
        let tau_c0 = self.knee_stress(current, 1.0);
        let f = match &self.law {
            FlowLawKind::Biviscous(_) | FlowLawKind::Bingham(_) if tau_c0 == 0.0 => {
                self.arc_force(&Newtonian, 0.0, position, velocity)
            }
            FlowLawKind::Newtonian(l) => self.arc_force(l, 0.0, position, velocity),
            FlowLawKind::Biviscous(l) => self.arc_force(l, tau_c0, position, velocity),
            FlowLawKind::Bingham(l) => self.arc_force(l, tau_c0, position, velocity),
        }?;
        // A state so extreme that the force overflows (a run blowing up, a wild input) is an
        // error the caller can act on (the integrator shortens its step), never a NaN.
        let finite = f.force.iter().all(|v| v.is_finite())
            && f.jacobian.iter().flatten().all(|v| v.is_finite())
            && f.position_jacobian.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err(MrsfdError::invalid(
                "journal state",
                format!("position {position:?} m, velocity {velocity:?} m/s, current {current} A"),
                "a state whose film force is finite",
            ));
        }
        Ok(f)
    }

    /// Linearization at zero journal velocity, used only to start the journal solve:
    /// the mean of the two half-circle operators, −R η_eff L³/2 ∫₀^{2π} n nᵀ/h³ dφ.
    fn rest_jacobian(&self, eta_eff: f64, position: [f64; 2]) -> [[f64; 2]; 2] {
        const N: usize = 32;
        let mut j = [[0.0; 2]; 2];
        let scale = -self.radius * eta_eff * self.length.powi(3) * 0.5;
        for k in 0..N {
            let phi = 2.0 * PI * (k as f64) / (N as f64);
            let (s, c) = phi.sin_cos();
            let h = self.clearance - position[0] * c - position[1] * s;
            let w = scale * (2.0 * PI / N as f64) / (h * h * h);
            j[0][0] += w * c * c;
            j[0][1] += w * c * s;
            j[1][1] += w * s * s;
        }
        j[1][0] = j[0][1];
        j
    }

    fn arc_force<L: FlowLaw>(
        &self,
        law: &L,
        tau_c0: f64,
        position: [f64; 2],
        velocity: [f64; 2],
    ) -> Result<FilmForce> {
        let speed = velocity[0].hypot(velocity[1]);
        if speed == 0.0 {
            if law.jumps_at_arc_ends() {
                return Err(MrsfdError::invalid(
                    "journal velocity",
                    0.0,
                    "non-zero for the Bingham film (its force is set-valued at rest)",
                ));
            }
            let eta_eff = if law.core_border().is_some() {
                self.core_viscosity
            } else {
                self.viscosity
            };
            return Ok(FilmForce {
                force: [0.0; 2],
                jacobian: self.rest_jacobian(eta_eff, position),
                position_jacobian: [[0.0; 2]; 2],
            });
        }
        let vhat = [velocity[0] / speed, velocity[1] / speed];
        let that = [-vhat[1], vhat[0]];
        let r_along = position[0] * vhat[0] + position[1] * vhat[1];
        let r_across = position[0] * that[0] + position[1] * that[1];

        // A(θ) = a0 cos θ h^{n_y − 2} with θ measured from the velocity direction.
        let a0 = if tau_c0 > 0.0 {
            6.0 * self.viscosity * speed * self.length / tau_c0
        } else {
            f64::INFINITY
        };
        let h_at = |theta: f64| {
            let (s, c) = theta.sin_cos();
            self.clearance - r_along * c - r_across * s
        };

        // Split the arc where the core border reaches the end plane.
        let (mut sigma_trailing, mut sigma_leading) = (0.0, 0.0);
        let mut whole_arc_core = false;
        let m = self.yield_exponent - 2.0;
        let eccentricity = position[0].hypot(position[1]) / self.clearance;
        // With the core at the centre but not certain everywhere, and no single peak of A
        // to split about, the half circle is summed unsplit with every angle tested.
        let mut unsplit = false;
        if let Some(a_border) = law.core_border() {
            // The yielded part of the arc lies about the largest A: the centre θ = 0 unless
            // the journal sits off the velocity direction and the film is near its core
            // threshold there (then A peaks towards the thinner film).
            let mut peak = 0.0;
            let mut a_peak = a0 * h_at(0.0).powf(m);
            if a_peak <= a_border {
                let h_extreme = self.clearance * (1.0 - eccentricity.copysign(-m));
                if a0 * h_extreme.powf(m) > a_border {
                    if m < 0.0 {
                        // One peak on the arc for n_y < 2 (scanned: m from −1.9 to −0.5,
                        // eccentricity to 0.99). For n_y > 2 ln A can dip at the centre
                        // between two peaks.
                        peak = self.largest_load_parameter_angle(r_along, r_across, eccentricity);
                        a_peak = a0 * peak.cos() * h_at(peak).powf(m);
                    } else {
                        unsplit = true;
                    }
                }
            }
            if unsplit {
                // Summed unsplit below.
            } else if a_peak <= a_border {
                whole_arc_core = true;
            } else {
                sigma_trailing = self.core_border_angle(
                    a0,
                    a_border,
                    r_along,
                    r_across,
                    ArcEnd::Trailing,
                    FRAC_PI_2 + peak,
                );
                sigma_leading = self.core_border_angle(
                    a0,
                    a_border,
                    r_along,
                    r_across,
                    ArcEnd::Leading,
                    FRAC_PI_2 - peak,
                );
            }
        }

        // Inside the core the ratios are constant: those points need neither the knee
        // stress (a pow) nor the table. The end strips are certain core while ln A =
        // ln sin σ + m ln h + const rises from the arc end (σ = 0), which holds while
        // cot σ > |m| ε/(1 − ε) with ε = |r|/c and m = n_y − 2; past that the strip points
        // are tested like the rest. (Skipping on one angle's test alone was 2.5e-2 off at
        // 0.7 c: tests/film_properties.rs.)
        let core_ratios = law
            .core_border()
            .map(|a_border| law.load_ratios(0.5 * a_border));
        let strip_is_core = |sigma: f64| {
            sigma < FRAC_PI_2 && sigma.tan() * m.abs() * eccentricity < 1.0 - eccentricity
        };
        let half_eta_l3 = 0.5 * self.viscosity * self.length.powi(3);
        let mut acc = Accumulator::default();
        // One angle, given as (sin θ, cos θ), with its weight and whether it is certain core;
        // one division and one power per angle.
        let mut add = |(s, c): (f64, f64), weight: f64, in_core: bool| {
            let n = [vhat[0] * c + that[0] * s, vhat[1] * c + that[1] * s];
            let h = self.clearance - position[0] * n[0] - position[1] * n[1];
            let q = speed * c;
            let inv_h = 1.0 / h;
            // W = η L³ q r₁(A) / (2 h³), A = a0 cos θ h^{n_y − 2}.
            let base = half_eta_l3 * inv_h * inv_h * inv_h;
            let (r1, r2) = match core_ratios {
                Some(ratios) if in_core => ratios,
                _ if tau_c0 > 0.0 => law.load_ratios(a0 * c * h.powf(m)),
                _ => (1.0, 1.0),
            };
            // ∂W/∂h at fixed q: base ∝ h⁻³, A ∝ h^{n_y − 2}, and A r₁'(A) = r₂ − r₁
            // (from ∂W/∂q = base r₂).
            let load = base * q * r1;
            let load_per_h = (-3.0 * load + base * q * (r2 - r1) * m) * inv_h;
            acc.add(n, weight * load, weight * base * r2, weight * load_per_h);
        };

        let theta_lo = -FRAC_PI_2 + sigma_trailing;
        let theta_hi = FRAC_PI_2 - sigma_leading;
        let rules = self.rules(eccentricity);
        if whole_arc_core || unsplit || law.core_border().is_none() {
            // Smooth, or (Bingham) a square-root edge: one map at most.
            let depth = usize::from(law.jumps_at_arc_ends());
            for &(trig, w) in &rules.half_circle[depth] {
                add(trig, w, whole_arc_core);
            }
        } else {
            on_interval(&rules.arc[2], theta_lo, theta_hi, &mut |t, w| {
                add(t.sin_cos(), w, false)
            });
            let trailing_core = strip_is_core(sigma_trailing);
            on_interval(&rules.edge, -FRAC_PI_2, theta_lo, &mut |t, w| {
                add(t.sin_cos(), w, trailing_core)
            });
            let leading_core = strip_is_core(sigma_leading);
            on_interval(&rules.edge, theta_hi, FRAC_PI_2, &mut |t, w| {
                add(t.sin_cos(), w, leading_core)
            });
        }

        let scale = -2.0 * self.radius;
        // ∂h/∂r = −n, so ∂F/∂r = −scale Σ w ∂W/∂h n nᵀ (the arc turns with v only).
        let mut out = FilmForce {
            force: [scale * acc.fy, scale * acc.fz],
            jacobian: [
                [scale * acc.jyy, scale * acc.jyz],
                [scale * acc.jyz, scale * acc.jzz],
            ],
            position_jacobian: [
                [-scale * acc.pyy, -scale * acc.pyz],
                [-scale * acc.pyz, -scale * acc.pzz],
            ],
        };
        if law.jumps_at_arc_ends() {
            // The arc turns with the velocity and the load is finite at its ends:
            // ∂/∂v of the moving limits adds −2R (W₊ + W₋) t tᵀ / |v|.
            let plug =
                |h: f64| tau_c0 * h.powf(-self.yield_exponent) * self.length.powi(2) / (4.0 * h);
            let w_ends = plug(self.clearance - r_across) + plug(self.clearance + r_across);
            let k = scale * w_ends / speed;
            out.jacobian[0][0] += k * that[0] * that[0];
            out.jacobian[0][1] += k * that[0] * that[1];
            out.jacobian[1][0] += k * that[0] * that[1];
            out.jacobian[1][1] += k * that[1] * that[1];
        }
        Ok(out)
    }

    /// The angle of the largest load parameter A(θ) ∝ cos θ h(θ)^{n_y − 2} on the arc (one
    /// peak, n_y < 2): the root of d ln A/dθ = −tan θ + m h'/h. As |m h'/h| ≤ |m| ε/(1 − ε),
    /// the root lies within atan(|m| ε/(1 − ε)) of the centre.
    fn largest_load_parameter_angle(&self, r_along: f64, r_across: f64, eccentricity: f64) -> f64 {
        let m = self.yield_exponent - 2.0;
        let slope = |theta: f64| {
            let (s, c) = theta.sin_cos();
            let h = self.clearance - r_along * c - r_across * s;
            let dh = r_along * s - r_across * c;
            -s / c + m * dh / h
        };
        let reach = (m.abs() * eccentricity / (1.0 - eccentricity)).atan();
        let (a, b) = if slope(0.0) > 0.0 {
            (0.0, reach)
        } else {
            (-reach, 0.0)
        };
        let (fa, fb) = (slope(a), slope(b));
        if fa <= 0.0 {
            return a;
        }
        if fb >= 0.0 {
            return b;
        }
        falling_zero(a, b, fa, fb, slope)
    }

    /// Distance σ from an arc end to where A(θ) = a_border, by safeguarded Newton
    /// on ln A − ln a_border, which is close to linear in ln σ near the end.
    fn core_border_angle(
        &self,
        a0: f64,
        a_border: f64,
        r_along: f64,
        r_across: f64,
        end: ArcEnd,
        bracket_end: f64,
    ) -> f64 {
        let sign = match end {
            ArcEnd::Trailing => -1.0,
            ArcEnd::Leading => 1.0,
        };
        let m = self.yield_exponent - 2.0;
        // θ = sign (π/2 − σ): cos θ = sin σ, sin θ = sign cos σ.
        let f_df = |sigma: f64| {
            let (s, c) = sigma.sin_cos();
            let h = self.clearance - r_along * s - r_across * sign * c;
            let dh = -r_along * c + r_across * sign * s;
            let f = s.ln() + m * h.ln() + (a0 / a_border).ln();
            let df = c / s + m * dh / h;
            (f, df)
        };
        let (mut lo, mut hi) = (0.0_f64, bracket_end);
        let h_end = self.clearance - r_across * sign;
        let mut sigma = ((a_border / a0) * h_end.powf(-m))
            .min(1.0)
            .asin()
            .clamp(1e-300, 0.5 * bracket_end);
        for _ in 0..100 {
            let (f, df) = f_df(sigma);
            if f == 0.0 {
                return sigma;
            }
            if f > 0.0 {
                hi = sigma;
            } else {
                lo = sigma;
            }
            // A Newton step onto a bracket end is kept: the end may be the root itself
            // (f rounds to 0 there), and bisecting towards it would never stop.
            let mut next = sigma - f / df;
            if !(next >= lo && next <= hi && next.is_finite()) {
                next = 0.5 * (lo + hi);
            }
            // f carries the rounding of three logarithms (~1e-15): 1e-13 is its floor.
            if (next - sigma).abs() <= 1e-13 * sigma + 1e-300 || hi - lo <= 1e-13 * hi {
                return next;
            }
            sigma = next;
        }
        sigma
    }
}

#[derive(Default)]
pub(super) struct Accumulator {
    fy: f64,
    fz: f64,
    jyy: f64,
    jyz: f64,
    jzz: f64,
    pyy: f64,
    pyz: f64,
    pzz: f64,
}

impl Accumulator {
    /// One point: its load W, ∂W/∂q and ∂W/∂h (quadrature weight included).
    #[inline]
    fn add(&mut self, n: [f64; 2], load: f64, load_rate: f64, load_per_h: f64) {
        self.fy += load * n[0];
        self.fz += load * n[1];
        self.jyy += load_rate * n[0] * n[0];
        self.jyz += load_rate * n[0] * n[1];
        self.jzz += load_rate * n[1] * n[1];
        self.pyy += load_per_h * n[0] * n[0];
        self.pyz += load_per_h * n[0] * n[1];
        self.pzz += load_per_h * n[1] * n[1];
    }
}
