//! Interim main job (until the closed loop exists): loads each Unitree model, built-in and from
//! URDF, and prints its mass, joint limits and a dynamics evaluation at a standing pose — the
//! diagonal of M, the gravity torques the joints must hold, and the foot positions.
//!
//! Usage: `demo [URDF_PATH]` — with a path, that URDF is loaded too (it must follow Unitree's
//! joint naming); without, the A1 and Go1 copies in firmware/model/urdf/ are.

use std::path::Path;

use quad_model::{
    Data, Leg, Model, compute_foot_jacobians, compute_generalized_gravity, crba, forward_kinematics,
};

const JOINT_NAMES: [&str; 3] = ["hip", "thigh", "calf"];

fn show(label: &str, model: &Model) {
    println!(
        "\n== {label}: \"{}\", total mass {:.4} kg, foot radius {:.4} m",
        model.name(),
        model.total_mass(),
        model.foot_radius()
    );
    let l = model.limits();
    println!("   joint limits (Unitree order)        q_min     q_max    dq_max   tau_max");
    for leg in Leg::ALL {
        for (p, part) in JOINT_NAMES.iter().enumerate() {
            let j = leg.first_joint() + p;
            println!(
                "   {:>2} {:<5} (joint {:>2})         {:>9.3} {:>9.3} {:>9.2} {:>9.2}",
                leg.name(),
                part,
                j,
                l.q_min[j],
                l.q_max[j],
                l.dq_max[j],
                l.tau_max[j]
            );
        }
    }
    let height = 0.28;
    let q = model.standing_configuration(height);
    let mut data = Data::new(model);
    let m = *crba(model, &mut data, &q);
    let g = *compute_generalized_gravity(model, &mut data, &q);
    forward_kinematics(model, &mut data, &q);
    compute_foot_jacobians(model, &mut data, &q);
    println!(
        "   standing at base height {:.3} m: joint angles {:?}",
        q[2],
        fmt(&q.as_slice()[7..])
    );
    println!(
        "   M diagonal (kg, kg·m²): {:?}",
        fmt(&(0..18).map(|i| m[(i, i)]).collect::<Vec<_>>())
    );
    println!(
        "   gravity g(q): base force {:?} N, base torque {:?} N·m",
        fmt(&g.as_slice()[0..3]),
        fmt(&g.as_slice()[3..6])
    );
    println!(
        "   joint gravity torques (N·m): {:?}",
        fmt(&g.as_slice()[6..])
    );
    for leg in Leg::ALL {
        let p = data.foot_position[leg.index()];
        println!(
            "   foot {}: ({:+.4}, {:+.4}, {:+.4}) m",
            leg.name(),
            p.x,
            p.y,
            p.z
        );
    }
}

fn fmt(v: &[f64]) -> Vec<String> {
    v.iter().map(|x| format!("{x:.4}")).collect()
}

fn load(path: &Path) -> Result<Model, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Model::from_urdf_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn main() {
    println!(
        "quad_model demo: Unitree models and their dynamics (SI units; q = [p, quat xyzw, 12 joints])"
    );
    show("built-in Go1", &Model::go1());
    show("built-in A1", &Model::a1());
    show("built-in Aliengo", &Model::aliengo());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let paths: Vec<std::path::PathBuf> = match std::env::args().nth(1) {
        Some(p) => vec![p.into()],
        None => vec![
            root.join("firmware/model/urdf/go1.urdf"),
            root.join("firmware/model/urdf/a1.urdf"),
        ],
    };
    for path in paths {
        match load(&path) {
            Ok(model) => show(
                &format!(
                    "from URDF {}",
                    path.file_name().unwrap_or_default().to_string_lossy()
                ),
                &model,
            ),
            Err(e) => {
                eprintln!("demo: cannot load {e}");
                std::process::exit(1);
            }
        }
    }
}
