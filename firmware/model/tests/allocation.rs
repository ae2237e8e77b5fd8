//! Zero heap allocations in the real-time algorithms: 10,000 calls of each, counted by the
//! project's counting global allocator (per thread, so parallel tests do not interfere).

use alloc_counter::{CountingAllocator, count_allocations};
use quad_model::{
    Data, Model, TangentVector, center_of_mass, compute_centroidal_momentum_matrix,
    compute_foot_bias_accelerations, compute_foot_jacobians, compute_generalized_gravity, crba,
    difference, forward_kinematics, integrate, jacobian_center_of_mass, nonlinear_effects, rnea,
};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

const CALLS: usize = 10_000;

#[test]
fn algorithms_do_not_allocate() {
    let model = Model::go1();
    let mut data = Data::new(&model);
    let q0 = model.standing_configuration(0.3);
    let mut v = TangentVector::zeros();
    for i in 0..18 {
        v[i] = 0.1 * (i as f64 + 1.0).sin();
    }
    let a = v * 3.0;
    // Each algorithm alone, so a regression names its culprit; inputs vary per call so nothing
    // is hoisted out of the loop.
    let mut sink = 0.0;
    let mut run = |name: &str, f: &mut dyn FnMut(&mut Data, f64) -> f64| {
        let (s, allocations) = count_allocations(|| {
            let mut s = 0.0;
            for k in 0..CALLS {
                s += f(&mut data, k as f64 * 1e-4);
            }
            s
        });
        sink += s;
        assert_eq!(
            allocations, 0,
            "{name} allocated {allocations} times in {CALLS} calls"
        );
    };
    let q_at = |t: f64| {
        let mut q = q0;
        q[8] += t;
        q
    };
    run("rnea", &mut |d, t| rnea(&model, d, &q_at(t), &v, &a)[2]);
    run("nonlinear_effects", &mut |d, t| {
        nonlinear_effects(&model, d, &q_at(t), &v)[2]
    });
    run("compute_generalized_gravity", &mut |d, t| {
        compute_generalized_gravity(&model, d, &q_at(t))[2]
    });
    run("crba", &mut |d, t| crba(&model, d, &q_at(t))[(0, 0)]);
    run("forward_kinematics", &mut |d, t| {
        forward_kinematics(&model, d, &q_at(t));
        d.foot_position[0].z
    });
    run("compute_foot_jacobians", &mut |d, t| {
        compute_foot_jacobians(&model, d, &q_at(t));
        d.foot_jacobian[0][(0, 8)]
    });
    run("compute_foot_bias_accelerations", &mut |d, t| {
        compute_foot_bias_accelerations(&model, d, &q_at(t), &v);
        d.foot_bias_acceleration[0].z
    });
    run("center_of_mass", &mut |d, t| {
        center_of_mass(&model, d, &q_at(t)).z
    });
    run("jacobian_center_of_mass", &mut |d, t| {
        jacobian_center_of_mass(&model, d, &q_at(t))[(0, 8)]
    });
    run("compute_centroidal_momentum_matrix", &mut |d, t| {
        compute_centroidal_momentum_matrix(&model, d, &q_at(t))[(4, 8)]
    });
    run("integrate", &mut |_, t| integrate(&q_at(t), &v)[6]);
    run("difference", &mut |_, t| difference(&q0, &q_at(t))[7]);
    assert!(sink.is_finite());
}

#[test]
fn the_counter_sees_allocations() {
    // Guards against a counter that never counts (the test above could not fail then).
    let (_v, allocations) = count_allocations(|| std::hint::black_box(vec![1u8; 64]));
    assert!(allocations >= 1);
}
