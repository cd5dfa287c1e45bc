//! min and max of finite floats as single instructions (`f64::min`/`max` also handle NaN, which
//! costs a compare and blend in the hot loops; positions, h and velocities here are finite).

#[inline(always)]
pub fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

#[inline(always)]
pub fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}
