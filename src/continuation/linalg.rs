//! Small fixed-size linear algebra of the engine: the bordered system [J; bᵀ] and null vectors.

use nalgebra::{SMatrix, SVector};

/// Solves [J; borderᵀ] z = rhs; `None` when the matrix is singular or the answer is not finite.
pub(crate) fn solve_bordered<const M: usize, const N: usize>(
    jac: &SMatrix<f64, M, N>,
    border: &SVector<f64, N>,
    rhs: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    const { assert!(N == M + 1, "a curve needs N = M + 1 unknowns") };
    // Straight into plain column-major arrays: this runs a few hundred times per path.
    let j: &[[f64; M]; N] = &jac.data.0;
    let mut a = [[0.0; N]; N];
    for (col, (dst, src)) in a.iter_mut().zip(j.iter()).enumerate() {
        dst[..M].copy_from_slice(src);
        dst[M] = border[col];
    }
    let z = lu_solve_arrays(a, rhs.data.0[0])?;
    z.iter().all(|v| v.is_finite()).then(|| SVector::from(z))
}

/// Gaussian elimination with partial pivoting on a small square system, in place and without
/// allocation. `None` on a zero pivot (the caller checks finiteness: near a singularity the
/// answer is huge rather than absent, and Newton's residual test rejects it).
#[cfg(test)]
pub(crate) fn lu_solve<const N: usize>(
    a: SMatrix<f64, N, N>,
    b: SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    lu_solve_arrays(a.data.0, b.data.0[0]).map(SVector::from)
}

/// The elimination itself on a column-major array m[column][row]. Every loop runs over the
/// full 0..N so that, N being a constant, the compiler unrolls them and folds the `i > k` tests
/// (iterator forms with `k + 1..` bounds stay rolled and cost a third more instructions).
#[allow(clippy::needless_range_loop)]
pub(crate) fn lu_solve_arrays<const N: usize>(
    mut m: [[f64; N]; N],
    mut r: [f64; N],
) -> Option<[f64; N]> {
    for k in 0..N {
        let mut p = k;
        let mut best = m[k][k].abs();
        for i in 0..N {
            if i > k && m[k][i].abs() > best {
                best = m[k][i].abs();
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return None;
        }
        if p != k {
            for col in m.iter_mut() {
                col.swap(k, p);
            }
            r.swap(k, p);
        }
        let inv = 1.0 / m[k][k];
        for i in 0..N {
            if i > k {
                let f = m[k][i] * inv;
                for j in 0..N {
                    if j > k {
                        m[j][i] -= f * m[j][k];
                    }
                }
                r[i] -= f * r[k];
            }
        }
    }
    for kk in 0..N {
        let k = N - 1 - kk;
        let mut v = r[k];
        for j in 0..N {
            if j > k {
                v -= m[j][k] * r[j];
            }
        }
        r[k] = v / m[k][k];
    }
    Some(r)
}

/// Determinant by the same elimination.
pub(crate) fn determinant<const N: usize>(mut a: SMatrix<f64, N, N>) -> f64 {
    let mut det = 1.0;
    for k in 0..N {
        let Some(p) = (k..N).max_by(|&i, &j| a[(i, k)].abs().total_cmp(&a[(j, k)].abs())) else {
            return 0.0;
        };
        if a[(p, k)] == 0.0 {
            return 0.0;
        }
        if p != k {
            a.swap_rows(p, k);
            det = -det;
        }
        let pivot = a[(k, k)];
        det *= pivot;
        for i in k + 1..N {
            let f = a[(i, k)] / pivot;
            for j in k + 1..N {
                a[(i, j)] -= f * a[(k, j)];
            }
        }
    }
    det
}

/// The fold condition of the linear combination cᵀx on J: det([J; cᵀ]) normalised by the product
/// of J's row norms and |c| (which never vanish). Zero exactly where cᵀτ is, τ the tangent (c is
/// then in J's row space); for c = e_k it is ± det(J without column k) over the row norms.
pub(crate) fn fold_condition<const M: usize, const N: usize>(
    jac: &SMatrix<f64, M, N>,
    c: &SVector<f64, N>,
) -> f64 {
    const { assert!(N == M + 1, "a curve needs N = M + 1 unknowns") };
    // A single coordinate: the M×M minor, a smaller determinant.
    let mut nonzero = (0..N).filter(|&j| c[j] != 0.0);
    if let (Some(k), None) = (nonzero.next(), nonzero.next()) {
        return c[k].signum() * coordinate_fold_condition(jac, k);
    }
    let mut a = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        for i in 0..M {
            a[(i, j)] = jac[(i, j)];
        }
        a[(M, j)] = c[j];
    }
    let rows: f64 = (0..M).map(|i| jac.row(i).norm()).product::<f64>() * c.norm();
    determinant(a) / rows
}

/// The fold condition of coordinate k on J: det(J without column k), normalised by the product
/// of J's row norms. Zero exactly where the tangent's k-component is.
pub(crate) fn coordinate_fold_condition<const M: usize, const N: usize>(
    jac: &SMatrix<f64, M, N>,
    coordinate: usize,
) -> f64 {
    let mut minor = SMatrix::<f64, M, M>::zeros();
    for (jj, col) in (0..N).filter(|&c| c != coordinate).enumerate() {
        for i in 0..M {
            minor[(i, jj)] = jac[(i, col)];
        }
    }
    let rows: f64 = (0..M).map(|i| jac.row(i).norm()).product();
    determinant(minor) / rows
}

/// Unit tangent: the null vector of J normalised and oriented so that borderᵀ τ > 0.
pub(crate) fn tangent<const M: usize, const N: usize>(
    jac: &SMatrix<f64, M, N>,
    border: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    let mut e = SVector::<f64, N>::zeros();
    e[N - 1] = 1.0;
    let z = solve_bordered(jac, border, &e)?;
    let norm = z.norm();
    (norm > 0.0 && norm.is_finite()).then(|| z / norm)
}

/// Null vector of J by signed maximal minors (the generalised cross product), normalised; `None`
/// when J is rank-deficient to working precision. Needs no border, so it starts a chart.
pub(crate) fn null_vector<const M: usize, const N: usize>(
    jac: &SMatrix<f64, M, N>,
    rank_tolerance: f64,
) -> Option<SVector<f64, N>> {
    const { assert!(N == M + 1, "a curve needs N = M + 1 unknowns") };
    // Rows scaled to unit size first: the kernel is the same, and the rank test below is then
    // relative to each equation's own size, not to the largest entry of J.
    let mut jac = *jac;
    for i in 0..M {
        let size = (0..N).map(|j| jac[(i, j)].abs()).fold(0.0, f64::max);
        if size > 0.0 && size.is_finite() {
            for j in 0..N {
                jac[(i, j)] /= size;
            }
        }
    }
    let mut z = SVector::<f64, N>::zeros();
    for skip in 0..N {
        let mut minor = SMatrix::<f64, M, M>::zeros();
        for (jj, j) in (0..N).filter(|&j| j != skip).enumerate() {
            for i in 0..M {
                minor[(i, jj)] = jac[(i, j)];
            }
        }
        let sign = if skip % 2 == 0 { 1.0 } else { -1.0 };
        z[skip] = sign * determinant(minor);
    }
    let norm = z.norm();
    (norm.is_finite() && norm > rank_tolerance).then(|| z / norm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{matrix, vector};

    #[test]
    fn null_vector_is_in_the_kernel() {
        let j = matrix![1.0, 2.0, 3.0; -1.0, 0.5, 4.0];
        let z = null_vector(&j, 1e-13).unwrap();
        assert!((j * z).amax() < 1e-15);
        assert!((z.norm() - 1.0).abs() < 1e-15);
        assert!(null_vector(&matrix![1.0, 2.0, 3.0; 2.0, 4.0, 6.0], 1e-13).is_none());
    }

    #[test]
    fn small_solves_match_nalgebra() {
        let a = matrix![0.0, 2.0, 1.0; 1.0, -1.0, 3.0; 4.0, 0.5, -2.0];
        let b = vector![1.0, 2.0, 3.0];
        let x = lu_solve(a, b).unwrap();
        assert!((a * x - b).amax() < 1e-14);
        assert!((determinant(a) - a.determinant()).abs() < 1e-13);
        assert!(lu_solve(matrix![1.0, 2.0; 2.0, 4.0], vector![1.0, 1.0]).is_none());
    }

    #[test]
    fn tangent_follows_the_border() {
        let j = matrix![0.0, 1.0];
        let t = tangent(&j, &vector![-0.2, 0.1]).unwrap();
        assert_eq!(t, vector![-1.0, 0.0]);
    }
}
