//! Scalar root finding: a bracketing scan and Brent's method.

/// Brent's method on [a, b] with f(a)·f(b) ≤ 0, to |Δx| ≤ `tol`. None without a bracket, when
/// f is not finite at a trial point (the bracket would then close on it, not on a root), or if
/// 200 iterations do not converge.
pub fn brent(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> Option<f64> {
    let (mut fa, mut fb) = (f(a), f(b));
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa * fb > 0.0 || !fa.is_finite() || !fb.is_finite() {
        return None;
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb * fc > 0.0 {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
        if !fb.is_finite() {
            return None;
        }
    }
    None
}

/// Every root of f on a grid of `n` log-spaced points in [lo, hi], refined by Brent, ascending.
/// A pair of roots between two grid points, which leaves no sign change on the grid (f just
/// touching zero: a barely existing pair of ILRs), is found at the grid's local extremum of f
/// nearest zero: f's extremum there is located by golden section, and if it lies across zero
/// the two roots either side of it are refined.
pub fn all_roots_log(f: impl Fn(f64) -> f64, lo: f64, hi: f64, n: usize, tol: f64) -> Vec<f64> {
    let ratio = (hi / lo).powf(1.0 / (n - 1) as f64);
    let xs: Vec<f64> = (0..n).map(|i| lo * ratio.powi(i as i32)).collect();
    let fs: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
    let mut roots = Vec::new();
    for i in 0..n - 1 {
        let (x0, x1, f0, f1) = (xs[i], xs[i + 1], fs[i], fs[i + 1]);
        if f0 == 0.0 {
            roots.push(x0);
        } else if f0 * f1 < 0.0 {
            if let Some(r) = brent(&f, x0, x1, tol) {
                roots.push(r);
            }
        } else if i > 0 && f1 != 0.0 {
            // |f| smallest at x0 among its neighbours, all of one sign: look between them.
            let (fm, s) = (fs[i - 1], f0.signum());
            if fm * s > 0.0 && f1 * s > 0.0 && f0 * s < fm * s && f0 * s < f1 * s {
                let g = |x: f64| s * f(x);
                let xmin = golden_min(g, xs[i - 1], x1, tol);
                if g(xmin) < 0.0 {
                    roots.extend(brent(&f, xs[i - 1], xmin, tol));
                    roots.extend(brent(&f, xmin, x1, tol));
                }
            }
        }
    }
    roots.sort_by(f64::total_cmp);
    roots
}

/// The minimum of a unimodal g on [a, b] by golden section, to |Δx| ≤ `tol` (or the
/// floating-point spacing at a and b, whichever is wider: a `tol` of 0 still ends).
fn golden_min(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut gc, mut gd) = (g(c), g(d));
    while (b - a).abs() > tol.max(4.0 * f64::EPSILON * a.abs().max(b.abs())) {
        if gc < gd {
            (b, d, gd) = (d, c, gc);
            c = b - r * (b - a);
            gc = g(c);
        } else {
            (a, c, gc) = (c, d, gd);
            d = a + r * (b - a);
            gd = g(d);
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two roots 0.05% apart, far closer than the grid's 3% spacing: no sign change on the grid,
    /// found from the dip between them; a dip that stays above zero gives none.
    #[test]
    fn finds_a_pair_of_roots_between_two_grid_points() {
        let r = all_roots_log(|x| (x - 1.0) * (x - 1.0005), 0.01, 100.0, 300, 1e-13);
        assert_eq!(r.len(), 2, "{r:?}");
        assert!((r[0] - 1.0).abs() < 1e-12 && (r[1] - 1.0005).abs() < 1e-12, "{r:?}");
        let upside_down = all_roots_log(|x| -(x - 3.0) * (x - 3.001), 0.01, 100.0, 300, 1e-13);
        assert_eq!(upside_down.len(), 2, "{upside_down:?}");
        assert!(all_roots_log(|x| (x - 1.0).powi(2) + 1e-6, 0.01, 100.0, 300, 1e-13).is_empty());
    }

    /// A function that is NaN where it cannot be evaluated (as a failed orbit integration reads)
    /// has no root there: Brent says so instead of closing its bracket on the NaN point. A
    /// tolerance of 0 ends at the floating-point spacing, in both searches.
    #[test]
    fn a_nan_is_no_root_and_a_zero_tolerance_ends() {
        let f = |x: f64| if (0.4..0.6).contains(&x) { f64::NAN } else { x - 0.5 };
        assert_eq!(brent(f, 0.0, 1.0, 1e-12), None);
        let r = brent(|x: f64| x * x - 2.0, 0.0, 2.0, 0.0).unwrap();
        assert!((r - 2f64.sqrt()).abs() <= 4.0 * f64::EPSILON, "{r}");
        let m = golden_min(|x: f64| (x - 0.3).powi(2), 0.0, 1.0, 0.0);
        assert!((m - 0.3).abs() < 1e-7, "{m}");
    }

    #[test]
    fn finds_every_root_of_a_cubic() {
        let r = all_roots_log(|x| (x - 0.2) * (x - 2.0) * (x - 7.5), 0.01, 100.0, 500, 1e-13);
        assert_eq!(r.len(), 3);
        for (a, b) in r.iter().zip([0.2, 2.0, 7.5]) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
