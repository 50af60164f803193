use super::*;
use crate::kalman::constant_velocity;
use approx::assert_relative_eq;
use nalgebra::{DMatrix, DVector, Matrix2, Vector1, Vector2};
use std::ops::AddAssign;

/// RTS against the batch solution of the same linear Gaussian problem on a small case.
/// Unknowns X = [x_(−1), x_0 … x_(n−1)] (x_(−1) the state before the first sample, with
/// prior N(x0, P0)); the MAP estimate minimises
/// ‖x_(−1) − x0‖²_{P0⁻¹} + Σ ‖x_i − Φ x_(i−1)‖²_{Q⁻¹} + Σ ‖y_i − H x_i‖²_{R⁻¹},
/// a weighted least-squares problem solved here by its normal equations. The smoothed
/// means equal the solution and the smoothed covariances the diagonal blocks of the
/// inverse information matrix.
#[test]
#[allow(clippy::needless_range_loop)]
fn rts_equals_batch_least_squares() {
    let (h, q, r) = (0.1, 0.5, 0.04);
    let model = constant_velocity(h, q, r).unwrap();
    let x0 = Vector2::new(0.2, -0.1);
    let p0 = Matrix2::new(2.0, 0.3, 0.3, 1.0);
    let ys: Vec<Vector1<f64>> = [0.1, 0.35, 0.2, 0.6, 0.9, 0.7, 1.3, 1.1]
        .iter()
        .map(|&y| Vector1::new(y))
        .collect();
    let n = ys.len();
    let sm = rts_smooth(&model, x0, p0, &ys).unwrap();

    let dim = 2 * (n + 1);
    let mut info = DMatrix::<f64>::zeros(dim, dim);
    let mut rhs = DVector::<f64>::zeros(dim);
    let p0i = p0.try_inverse().unwrap();
    let qi = model.q().try_inverse().unwrap();
    let ri = 1.0 / r;
    // Prior on block 0.
    info.view_mut((0, 0), (2, 2)).add_assign(&p0i);
    rhs.rows_mut(0, 2).add_assign(&(p0i * x0));
    let phi = *model.phi();
    for i in 0..n {
        let (a, b) = (2 * i, 2 * (i + 1)); // x_(i−1) at a, x_i at b
                                           // Residual x_b − Φ x_a: Jacobian [−Φ, I].
        let ptqp = phi.transpose() * qi * phi;
        info.view_mut((a, a), (2, 2)).add_assign(&ptqp);
        info.view_mut((a, b), (2, 2))
            .add_assign(&(-phi.transpose() * qi));
        info.view_mut((b, a), (2, 2)).add_assign(&(-qi * phi));
        info.view_mut((b, b), (2, 2)).add_assign(&qi);
        // Measurement on x_b: H = [1, 0].
        info[(b, b)] += ri;
        rhs[b] += ri * ys[i][0];
    }
    let chol = info.clone().cholesky().unwrap();
    let sol = chol.solve(&rhs);
    let cov = chol.inverse();
    for i in 0..n {
        let b = 2 * (i + 1);
        assert_relative_eq!(sm.x[i][0], sol[b], max_relative = 1e-10, epsilon = 1e-12);
        assert_relative_eq!(
            sm.x[i][1],
            sol[b + 1],
            max_relative = 1e-10,
            epsilon = 1e-12
        );
        for (r_, c_) in [(0, 0), (0, 1), (1, 1)] {
            assert_relative_eq!(
                sm.p[i][(r_, c_)],
                cov[(b + r_, b + c_)],
                max_relative = 1e-9
            );
        }
    }
    // The last smoothed estimate is the last filtered one.
    assert_eq!(sm.x[n - 1], sm.filtered_x[n - 1]);
    // Smoothing never increases the variance.
    for i in 0..n {
        assert!(sm.p[i][(0, 0)] <= sm.filtered_p[i][(0, 0)] * (1.0 + 1e-12));
    }
}

#[test]
fn empty_and_bad_inputs() {
    let model = constant_velocity(0.1, 0.5, 0.04).unwrap();
    let sm = rts_smooth(&model, Vector2::zeros(), Matrix2::identity(), &[]).unwrap();
    assert!(sm.x.is_empty());
    let e = rts_smooth(
        &model,
        Vector2::zeros(),
        Matrix2::identity(),
        &[Vector1::new(1.0), Vector1::new(f64::NAN)],
    )
    .unwrap_err();
    assert!(e.to_string().contains("at step 1"), "{e}");
    assert!(rts_smooth(
        &model,
        Vector2::zeros(),
        -Matrix2::identity(),
        &[Vector1::new(1.0)]
    )
    .is_err());
}
