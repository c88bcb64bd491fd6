//! Eigen-decomposition of small symmetric matrices by cyclic Jacobi rotations: the evaluation's
//! alignment (4 × 4, Horn's quaternion method) and the floor's fit (3 × 3) share it.

/// Eigenvalues and eigenvectors (the columns of the second matrix, in the same order) of the
/// symmetric matrix `a`.
pub fn symmetric<const N: usize>(mut a: [[f64; N]; N]) -> ([f64; N], [[f64; N]; N]) {
    let mut v = [[0.0; N]; N];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..50 {
        let off: f64 = (0..N)
            .flat_map(|i| (0..N).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let scale: f64 = (0..N).map(|i| a[i][i] * a[i][i]).sum::<f64>() + off;
        if off <= 1e-30 * scale.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let sign = if theta >= 0.0 { 1.0 } else { -1.0 };
                let t = sign / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                // A ← Jᵀ A J: columns p, q, then rows p, q; V ← V J.
                for row in a.iter_mut() {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (row_p, row_q) = (a[p], a[q]);
                for k in 0..N {
                    a[p][k] = c * row_p[k] - s * row_q[k];
                    a[q][k] = s * row_p[k] + c * row_q[k];
                }
                for row in v.iter_mut() {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    (std::array::from_fn(|i| a[i][i]), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A = V Λ Vᵀ and VᵀV = I on a fixed spread of symmetric matrices, 3 × 3 and 4 × 4.
    fn check<const N: usize>(a: [[f64; N]; N]) {
        let (values, v) = symmetric(a);
        for i in 0..N {
            for j in 0..N {
                let back: f64 = (0..N).map(|k| v[i][k] * values[k] * v[j][k]).sum();
                assert!((back - a[i][j]).abs() < 1e-10, "{a:?}");
                let orth: f64 = (0..N).map(|k| v[k][i] * v[k][j]).sum();
                assert!((orth - f64::from(u8::from(i == j))).abs() < 1e-10);
            }
        }
    }

    #[test]
    fn the_decomposition_reconstructs_the_matrix() {
        for seed in 0..40u32 {
            let x = |i: usize, j: usize| (f64::from(seed) * 1.3 + (i * 7 + j * 3) as f64).sin() * 2.0;
            check::<3>(std::array::from_fn(|i| std::array::from_fn(|j| x(i.min(j), i.max(j)))));
            check::<4>(std::array::from_fn(|i| std::array::from_fn(|j| x(i.min(j), i.max(j)))));
        }
        check([[2.0, 0.0], [0.0, -1.0]]);
    }
}
