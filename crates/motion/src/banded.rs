//! A symmetric positive definite system with two bands either side of the diagonal, as the root
//! path's least squares gives it (velocity and acceleration terms couple at most three frames):
//! solved by its LDLᵀ factorisation in O(n), with no n × n matrix.

/// `A x = b` for symmetric `A` given by its diagonal `d`, first band `e` (`A[i][i + 1]`) and
/// second band `f` (`A[i][i + 2]`). `None` if `A` is not positive definite (a pivot at or below
/// zero) or the sizes disagree.
pub fn solve(d: &[f64], e: &[f64], f: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let n = d.len();
    if b.len() != n || e.len() != n.saturating_sub(1) || f.len() != n.saturating_sub(2) {
        return None;
    }
    // A = L D Lᵀ with unit lower L: l1[i] = L[i + 1][i], l2[i] = L[i + 2][i].
    let mut pivot = vec![0.0; n];
    let mut l1 = vec![0.0; n.saturating_sub(1)];
    let mut l2 = vec![0.0; n.saturating_sub(2)];
    for i in 0..n {
        let mut p = d[i];
        if i >= 1 {
            p -= l1[i - 1] * l1[i - 1] * pivot[i - 1];
        }
        if i >= 2 {
            p -= l2[i - 2] * l2[i - 2] * pivot[i - 2];
        }
        if p.is_nan() || p <= 0.0 {
            return None;
        }
        pivot[i] = p;
        if i + 1 < n {
            let mut a = e[i];
            if i >= 1 {
                a -= l1[i - 1] * l2[i - 1] * pivot[i - 1];
            }
            l1[i] = a / p;
        }
        if i + 2 < n {
            l2[i] = f[i] / p;
        }
    }
    let mut x = b.to_vec();
    for i in 0..n {
        if i >= 1 {
            x[i] -= l1[i - 1] * x[i - 1];
        }
        if i >= 2 {
            x[i] -= l2[i - 2] * x[i - 2];
        }
    }
    for i in 0..n {
        x[i] /= pivot[i];
    }
    for i in (0..n).rev() {
        if i + 1 < n {
            x[i] -= l1[i] * x[i + 1];
        }
        if i + 2 < n {
            x[i] -= l2[i] * x[i + 2];
        }
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Gaussian elimination with partial pivoting on the dense matrix: the reference.
    fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
        let n = b.len();
        for c in 0..n {
            let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap();
            a.swap(c, p);
            b.swap(c, p);
            for r in c + 1..n {
                let k = a[r][c] / a[c][c];
                let pivot_row = a[c].clone();
                for (x, y) in a[r][c..].iter_mut().zip(&pivot_row[c..]) {
                    *x -= k * y;
                }
                b[r] -= k * b[c];
            }
        }
        let mut x = vec![0.0; n];
        for r in (0..n).rev() {
            let s: f64 = (r + 1..n).map(|j| a[r][j] * x[j]).sum();
            x[r] = (b[r] - s) / a[r][r];
        }
        x
    }

    #[test]
    fn matches_dense_elimination_on_random_positive_definite_systems() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in [1, 2, 3, 5, 40] {
            // AᵀA of a random matrix with two bands below the diagonal, plus a ridge: SPD, pentadiagonal.
            let g: Vec<[f64; 3]> =
                (0..n).map(|_| [rng.gen_range(0.5..2.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)]).collect();
            let mut a = vec![vec![0.0; n]; n];
            for (r, row) in g.iter().enumerate() {
                let cols: Vec<(usize, f64)> = (0..3).filter(|k| r >= *k).map(|k| (r - k, row[k])).collect();
                for &(i, x) in &cols {
                    for &(j, y) in &cols {
                        a[i][j] += x * y;
                    }
                }
            }
            (0..n).for_each(|i| a[i][i] += 0.1);
            let b: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let d: Vec<f64> = (0..n).map(|i| a[i][i]).collect();
            let e: Vec<f64> = (0..n.saturating_sub(1)).map(|i| a[i][i + 1]).collect();
            let f: Vec<f64> = (0..n.saturating_sub(2)).map(|i| a[i][i + 2]).collect();
            let got = solve(&d, &e, &f, &b).unwrap();
            let want = dense_solve(a, b);
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() < 1e-9, "n {n}: {g} vs {w}");
            }
        }
    }

    #[test]
    fn refuses_a_matrix_that_is_not_positive_definite_and_mismatched_sizes() {
        assert_eq!(solve(&[1.0, -1.0], &[0.0], &[], &[1.0, 1.0]), None);
        assert_eq!(solve(&[1.0, 1.0], &[2.0], &[], &[1.0, 1.0]), None);
        assert_eq!(solve(&[1.0, 1.0], &[0.0], &[], &[1.0]), None);
        assert_eq!(solve(&[], &[], &[], &[]), Some(vec![]));
    }
}
