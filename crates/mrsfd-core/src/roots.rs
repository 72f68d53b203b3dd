//! Scalar roots shared by the modules: where a rate changes sign inside a bracket.

/// The zero of a rate that falls from + (at a) to − (at b) on [a, b], by Illinois regula
/// falsi, to 1e-10 (1 + |t|).
pub(crate) fn falling_zero(a: f64, b: f64, fa: f64, fb: f64, rate: impl Fn(f64) -> f64) -> f64 {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    let mut side = 0;
    for _ in 0..60 {
        let t = (a * fb - b * fa) / (fb - fa);
        let ft = rate(t);
        if (b - a) <= 1e-10 * (1.0 + t.abs()) || ft == 0.0 {
            return t;
        }
        if ft > 0.0 {
            a = t;
            fa = ft;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            b = t;
            fb = ft;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        }
    }
    0.5 * (a + b)
}
