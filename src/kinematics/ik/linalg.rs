//! The solver's linear algebra: the 6x6 symmetric positive definite solve
//! of every damped step.

use nalgebra::Vector6;

/// Solves `A x = b` for a symmetric positive definite 6x6 `A` given by its
/// lower triangle (Cholesky; about 10x faster here than the generic
/// decomposition). `None` when `A` is not positive definite.
#[inline]
#[allow(clippy::needless_range_loop)] // triangular index arithmetic reads best as loops
pub(super) fn solve_spd6(a: &[[f64; 6]; 6], b: &Vector6<f64>) -> Option<Vector6<f64>> {
    // L's diagonal is kept as reciprocals: the substitutions multiply
    // instead of dividing (twelve divisions in a row were a third of it).
    let mut l = [[0.0f64; 6]; 6];
    let mut inv = [0.0f64; 6];
    for j in 0..6 {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        inv[j] = 1.0 / d.sqrt();
        for i in (j + 1)..6 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv[j];
        }
    }
    let mut y = [0.0f64; 6];
    for i in 0..6 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s * inv[i];
    }
    let mut x = [0.0f64; 6];
    for i in (0..6).rev() {
        let mut s = y[i];
        for k in (i + 1)..6 {
            s -= l[k][i] * x[k];
        }
        x[i] = s * inv[i];
    }
    Some(Vector6::from(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spd_solve_matches_nalgebra() {
        let m = nalgebra::Matrix6::<f64>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 * 0.1);
        let a = m * m.transpose() + nalgebra::Matrix6::identity() * 0.5;
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, 0.0, 1.5);
        let lower: [[f64; 6]; 6] =
            std::array::from_fn(|i| std::array::from_fn(|j| if j <= i { a[(i, j)] } else { 0.0 }));
        let x = solve_spd6(&lower, &b).unwrap();
        assert!((a * x - b).norm() < 1e-10);
        assert!(solve_spd6(&[[0.0; 6]; 6], &b).is_none());
    }
}
