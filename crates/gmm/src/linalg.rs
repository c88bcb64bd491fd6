//! Small dense D × D helpers (row-major), used per component outside the hot loop.

/// Lower Cholesky factor of a symmetric matrix into `l`; returns log det, or `None` if the
/// matrix is not (numerically) positive definite.
pub(crate) fn cholesky_lower(a: &[f64], d: usize, l: &mut [f64]) -> Option<f64> {
    l.fill(0.0);
    let mut log_det = 0.0;
    for i in 0..d {
        for j in 0..=i {
            let mut s = a[i * d + j];
            for p in 0..j {
                s -= l[i * d + p] * l[j * d + p];
            }
            if i == j {
                if s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i * d + i] = s.sqrt();
                log_det += 2.0 * l[i * d + i].ln();
            } else {
                l[i * d + j] = s / l[j * d + j];
            }
        }
    }
    Some(log_det)
}

/// Inverse of a lower-triangular matrix (forward substitution on the identity's columns).
pub(crate) fn invert_lower(l: &[f64], d: usize, inv: &mut [f64]) {
    inv.fill(0.0);
    for col in 0..d {
        for i in col..d {
            let mut s = if i == col { 1.0 } else { 0.0 };
            for p in col..i {
                s -= l[i * d + p] * inv[p * d + col];
            }
            inv[i * d + col] = s / l[i * d + i];
        }
    }
}

/// |L⁻¹ (x − μ)|² given L⁻¹ (lower, row-major).
pub(crate) fn whitened_norm2(inv: &[f64], d: usize, x: &[f64], mu: &[f64]) -> f64 {
    let mut sum = 0.0;
    for j in 0..d {
        let z: f64 = (0..=j).map(|p| inv[j * d + p] * (x[p] - mu[p])).sum();
        sum += z * z;
    }
    sum
}

/// `out = A · B` for D × D row-major matrices.
pub(crate) fn matmul_small(a: &[f64], b: &[f64], d: usize, out: &mut [f64]) {
    for i in 0..d {
        for j in 0..d {
            out[i * d + j] = (0..d).map(|p| a[i * d + p] * b[p * d + j]).sum();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_and_inverse_reconstruct_the_matrix() {
        let a = [4.0, 2.0, 0.4, 2.0, 3.0, 0.5, 0.4, 0.5, 2.0];
        let mut l = [0.0; 9];
        let log_det = cholesky_lower(&a, 3, &mut l).unwrap();
        let det = 4.0 * (3.0 * 2.0 - 0.25) - 2.0 * (2.0 * 2.0 - 0.2) + 0.4 * (1.0 - 1.2);
        assert!((log_det - f64::ln(det)).abs() < 1e-12);
        let mut lt = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                lt[i * 3 + j] = l[j * 3 + i];
            }
        }
        let mut llt = [0.0; 9];
        matmul_small(&l, &lt, 3, &mut llt);
        for (x, y) in llt.iter().zip(&a) {
            assert!((x - y).abs() < 1e-12);
        }
        let mut inv = [0.0; 9];
        invert_lower(&l, 3, &mut inv);
        let mut eye = [0.0; 9];
        matmul_small(&inv, &l, 3, &mut eye);
        for i in 0..3 {
            for j in 0..3 {
                assert!((eye[i * 3 + j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let mut l = [0.0; 4];
        assert!(cholesky_lower(&[1.0, 2.0, 2.0, 1.0], 2, &mut l).is_none());
    }
}
