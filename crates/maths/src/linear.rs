//! Small dense linear systems: the proportion prior's conditional lengths solve one.

/// The solution of `a · x = b` by Gaussian elimination with partial pivoting; `None` when `a`
/// is singular (a pivot below 1e-12 of the largest entry) or a value is not finite.
pub fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    let largest = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(largest.is_finite() && largest > 0.0) || b.iter().any(|v| !v.is_finite()) {
        return None;
    }
    for col in 0..N {
        let pivot = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() <= 1e-12 * largest {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let (pivot_row, pivot_b) = (a[col], b[col]);
        for (row, rhs) in a.iter_mut().zip(b.iter_mut()).skip(col + 1) {
            let k = row[col] / pivot_row[col];
            for (x, p) in row.iter_mut().zip(&pivot_row).skip(col) {
                *x -= k * p;
            }
            *rhs -= k * pivot_b;
        }
    }
    let mut x = [0.0; N];
    for row in (0..N).rev() {
        let rest: f64 = (row + 1..N).map(|j| a[row][j] * x[j]).sum();
        x[row] = (b[row] - rest) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic spread of matrices: a · x reproduces b, and a known x comes back.
    #[test]
    fn solutions_satisfy_the_system_and_match_a_known_answer() {
        for seed in 0..50u32 {
            let entry = |i: usize, j: usize| {
                let h = (seed as usize * 131 + i * 17 + j * 29) % 97;
                h as f64 / 97.0 - 0.5 + if i == j { 0.3 } else { 0.0 }
            };
            let a: [[f64; 5]; 5] = std::array::from_fn(|i| std::array::from_fn(|j| entry(i, j)));
            let want: [f64; 5] = std::array::from_fn(|i| i as f64 - 2.0 + seed as f64 * 0.01);
            let b: [f64; 5] = std::array::from_fn(|i| (0..5).map(|j| a[i][j] * want[j]).sum());
            let Some(x) = solve(a, b) else { continue };
            for (got, want) in x.iter().zip(want) {
                assert!((got - want).abs() < 1e-8, "seed {seed}: {got} vs {want}");
            }
        }
        // A zero on the diagonal needs the pivot.
        assert_eq!(solve([[0.0, 1.0], [1.0, 0.0]], [2.0, 3.0]), Some([3.0, 2.0]));
    }

    #[test]
    fn singular_or_non_finite_systems_have_no_solution() {
        assert_eq!(solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 2.0]), None);
        assert_eq!(solve([[0.0; 3]; 3], [1.0; 3]), None);
        assert_eq!(solve([[1.0, 0.0], [0.0, f64::NAN]], [1.0, 1.0]), None);
        assert_eq!(solve([[1.0, 0.0], [0.0, 1.0]], [f64::INFINITY, 1.0]), None);
    }
}
