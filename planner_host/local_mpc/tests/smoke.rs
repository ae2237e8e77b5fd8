use local_mpc::mpc::state_from_pinocchio;
use local_mpc::*;
use nalgebra::{SVector, Vector3};

#[test]
fn stand_smoke() {
    let model = quad_model::Model::go1();
    let settings = LocalMpcSettings::default();
    let mut mpc = LocalMpc::new(&model, settings).unwrap();
    println!("params {:?}", mpc.params());
    let q = model.standing_configuration(0.28);
    let x0 = state_from_pinocchio(&q, &SVector::zeros(), 0.0);
    let p0 = x0.fixed_rows::<3>(0).into_owned();
    let target = move |t: f64| RobotTarget {
        p: p0 + Vector3::new(0.05 + 0.0 * t, 0.0, -0.03),
        theta: Vector3::zeros(),
        v: Vector3::zeros(),
        omega: Vector3::zeros(),
    };
    let contacts = ContactPlan::stance();
    for it in 0..8 {
        let t0 = std::time::Instant::now();
        let info = mpc.update(0.0, &x0, &target, &contacts);
        println!("{it}: {:?} {:?}", info, t0.elapsed());
    }
    let plan = mpc.plan().unwrap();
    println!("x_N {:?}", plan.states.last().unwrap().transpose());
    println!("F0 {:?}", plan.forces[0]);
}
