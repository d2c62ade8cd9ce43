//! Criterion benchmarks of the model: M(Q) together with C·Q̇ (issue "core": < 5 µs at n = 5 on
//! one core, linear in n), and the literal reference path for comparison; the residual of the
//! equations of motion and its Jacobians R_Q, R_V (the forward integrator's Newton matrix, and
//! the whole-horizon inverse's linearization) at n = 5.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use flexlink::kinematics::Geometry;
use flexlink::model::mass::Evaluation;
use flexlink::model::{Model, Rayleigh};
use flexlink::robot::Configuration;
use std::hint::black_box;

fn cpr(n: usize) -> Model {
    let geometry = Geometry {
        configuration: Configuration::PR,
        l1: 0.2,
        l2: 0.8,
        alpha0: 0.0,
        beta0: 0.0,
    };
    let damping = Some(Rayleigh {
        alpha: 0.005,
        beta: 0.007,
        joints: true,
    });
    Model::new(
        geometry,
        n,
        0.157,
        0.0785,
        2e10 * 2e-13,
        Some(0.02),
        damping,
        None,
    )
}

fn state(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let n = model.dofs();
    let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.01 * (i as f64).sin()).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.5 - 0.02 * (i as f64).cos()).collect();
    (q, qd)
}

fn mass_and_coriolis(c: &mut Criterion) {
    let mut g = c.benchmark_group("mass_and_coriolis");
    for n in [5usize, 20, 80] {
        let model = cpr(n);
        let (q, qd) = state(&model);
        let mut out = Evaluation::zeros(model.dofs());
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| model.evaluate_into(black_box(&q), black_box(&qd), &mut out))
        });
    }
    g.finish();
    let model = cpr(5);
    let (q, qd) = state(&model);
    c.bench_function("reference_literal_hessian_n5", |b| {
        b.iter(|| {
            (
                model.mass_matrix_reference(black_box(&q)),
                model.coriolis_reference(&q, &qd),
            )
        })
    });
}

fn residual(c: &mut Criterion) {
    use flexlink::dynamics::JacobianWeights;
    use nalgebra::{DMatrix, DVector};
    let model = cpr(5);
    let (q, qd) = state(&model);
    let n = model.dofs();
    let acc: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64).cos()).collect();
    let mut work = Evaluation::zeros(n);
    let mut res = DVector::zeros(n);
    c.bench_function("residual_n5", |b| {
        b.iter(|| model.residual_into(black_box(&q), &qd, &acc, [1.0, 2.0], &mut work, &mut res))
    });
    let mut out = DMatrix::zeros(n, n);
    let w = JacobianWeights {
        q: 1.0,
        v: 0.0,
        a: 0.0,
    };
    c.bench_function("residual_jacobian_n5", |b| {
        b.iter(|| model.residual_jacobian(black_box(&q), &qd, &acc, w, &mut out))
    });
}

criterion_group!(benches, mass_and_coriolis, residual);
criterion_main!(benches);
