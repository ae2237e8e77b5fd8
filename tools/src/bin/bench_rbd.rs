//! Rigid-body dynamics benchmark on the built-in Go1: RNEA, CRBA, all four foot Jacobians, CoM
//! (and the other quad_model algorithms), p50/p99/max in µs, ending with one JSON line.
//!
//! `--vs-pinocchio` also runs Pinocchio's C++ on the same model and configurations, with the same
//! timing method, and prints the ratio ours / Pinocchio per algorithm (p50). The C++ side
//! (tools/pinocchio/bench_pinocchio.cpp) is compiled once, header-only, with
//! `g++ -O3 -march=native` against the `pin` wheel's headers, cmeel-eigen's headers (pip-installed
//! into the cache on first use) and boost from the wheel; it is cached under
//! `<target dir>/pinocchio-bench/` and rebuilt only when its source changes. That build takes
//! several minutes on two cores, so it stays out of the test command.
//!
//! Method: each sample is the mean of a batch of consecutive calls over consecutive random
//! configurations (joint angles within the limits, random orientation, velocities and
//! accelerations), so timer overhead does not dominate sub-microsecond calls; both sides use
//! the same batch size and sample count.
//!
//! Options: `--samples N` (default 20000), `--batch N` (default 16), `--vs-pinocchio`.

use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use alloc_counter::{CountingAllocator, count_allocations};
use quad_model::{
    ConfigVector, Data, Model, TangentVector, center_of_mass, compute_centroidal_momentum_matrix,
    compute_foot_bias_accelerations, compute_foot_jacobians, compute_generalized_gravity, crba,
    jacobian_center_of_mass, nonlinear_effects, rnea,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tools::{LatencyStats, json_line};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

const N_CONFIGS: usize = 256;

struct Sample {
    q: ConfigVector,
    v: TangentVector,
    a: TangentVector,
}

fn configurations(model: &Model) -> Vec<Sample> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let limits = model.limits();
    (0..N_CONFIGS)
        .map(|_| {
            let mut q = ConfigVector::zeros();
            for i in 0..3 {
                q[i] = rng.random_range(-1.0..1.0);
            }
            let quat: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-6);
            for i in 0..4 {
                q[3 + i] = quat[i] / n;
            }
            for j in 0..12 {
                q[7 + j] = rng.random_range(limits.q_min[j]..limits.q_max[j]);
            }
            let v = TangentVector::from_fn(|_, _| rng.random_range(-2.0..2.0));
            let a = TangentVector::from_fn(|_, _| rng.random_range(-5.0..5.0));
            Sample { q, v, a }
        })
        .collect()
}

/// Times `f` on consecutive samples: `samples` batches of `batch` calls, each sample the batch
/// mean in µs. Returns the statistics and the heap allocations made while timing.
fn measure(
    samples: usize,
    batch: usize,
    configs: &[Sample],
    mut f: impl FnMut(&Sample) -> f64,
) -> (LatencyStats, u64, f64) {
    let mut sink = 0.0;
    for i in 0..2000 {
        sink += f(&configs[i % configs.len()]);
    }
    let mut out = vec![0.0; samples];
    let (s, allocations) = count_allocations(|| {
        let mut s = 0.0;
        let mut idx = 0;
        for slot in out.iter_mut() {
            let t0 = Instant::now();
            for b in 0..batch {
                s += f(&configs[(idx + b) % configs.len()]);
            }
            *slot = t0.elapsed().as_secs_f64() * 1e6 / batch as f64;
            idx = (idx + batch) % configs.len();
        }
        s
    });
    sink += s;
    (LatencyStats::from_samples_us(&mut out), allocations, sink)
}

fn arg_value(args: &[String], name: &str, default: usize) -> usize {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| {
            v.parse()
                .unwrap_or_else(|_| fail(&format!("{name} expects a number")))
        })
        .unwrap_or(default)
}

fn fail(message: &str) -> ! {
    eprintln!("bench_rbd: {message}");
    std::process::exit(1);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let samples = arg_value(&args, "--samples", 20_000);
    let batch = arg_value(&args, "--batch", 16).max(1);
    let vs_pinocchio = args.iter().any(|a| a == "--vs-pinocchio");

    let model = Model::go1();
    let mut data = Data::new(&model);
    let configs = configurations(&model);
    println!(
        "bench_rbd: quad_model on built-in Go1, {samples} samples × batch {batch}, {N_CONFIGS} random states (µs per call)"
    );

    let mut results: Vec<(&str, LatencyStats)> = Vec::new();
    let mut allocations = 0;
    let mut sink = 0.0;
    let mut record = |name: &'static str, (stats, allocs, s): (LatencyStats, u64, f64)| {
        println!("{}", stats.describe(name));
        results.push((name, stats));
        allocations += allocs;
        sink += s;
    };
    let d = &mut data;
    let m = &model;
    record(
        "rnea",
        measure(samples, batch, &configs, |c| {
            rnea(m, d, &c.q, &c.v, &c.a)[2]
        }),
    );
    record(
        "crba",
        measure(samples, batch, &configs, |c| crba(m, d, &c.q)[(0, 7)]),
    );
    record(
        "foot_jacobians",
        measure(samples, batch, &configs, |c| {
            compute_foot_jacobians(m, d, &c.q);
            d.foot_jacobian[0][(0, 7)] + d.foot_jacobian[3][(2, 15)]
        }),
    );
    record(
        "com",
        measure(samples, batch, &configs, |c| center_of_mass(m, d, &c.q).z),
    );
    record(
        "nonlinear_effects",
        measure(samples, batch, &configs, |c| {
            nonlinear_effects(m, d, &c.q, &c.v)[2]
        }),
    );
    record(
        "gravity",
        measure(samples, batch, &configs, |c| {
            compute_generalized_gravity(m, d, &c.q)[2]
        }),
    );
    record(
        "foot_bias_accelerations",
        measure(samples, batch, &configs, |c| {
            compute_foot_bias_accelerations(m, d, &c.q, &c.v);
            d.foot_bias_acceleration[0].z
        }),
    );
    record(
        "com_jacobian",
        measure(samples, batch, &configs, |c| {
            jacobian_center_of_mass(m, d, &c.q)[(0, 7)]
        }),
    );
    record(
        "centroidal_momentum_matrix",
        measure(samples, batch, &configs, |c| {
            compute_centroidal_momentum_matrix(m, d, &c.q)[(4, 7)]
        }),
    );
    println!("heap allocations while timing: {allocations}");
    if !sink.is_finite() {
        fail("non-finite result");
    }

    let mut fields: Vec<(&str, String)> = vec![
        ("robot", "\"go1\"".into()),
        ("samples", samples.to_string()),
        ("batch", batch.to_string()),
        ("allocations", allocations.to_string()),
    ];
    for (name, stats) in &results {
        fields.push((name, format!("{{{}}}", stats.json_fields())));
    }

    if vs_pinocchio {
        let pin = run_pinocchio(&configs, samples, batch);
        let p50 = |name: &str| {
            pin.get(name)
                .and_then(|v| v["p50_us"].as_f64())
                .unwrap_or_else(|| fail(&format!("Pinocchio output lacks {name}")))
        };
        // Same model, same states: order-independent sums over all states must agree.
        let mut check = Data::new(&model);
        let (mut sum_rnea, mut sum_crba, mut sum_com) = (0.0, 0.0, 0.0);
        for c in &configs {
            sum_rnea += rnea(&model, &mut check, &c.q, &c.v, &c.a).abs().sum();
            sum_crba += crba(&model, &mut check, &c.q).abs().sum();
            sum_com += center_of_mass(&model, &mut check, &c.q).abs().sum();
        }
        for (name, ours) in [("rnea", sum_rnea), ("crba", sum_crba), ("com", sum_com)] {
            let theirs = pin["checksum"][name].as_f64().unwrap_or(f64::NAN);
            let agree = (ours - theirs).abs() <= 1e-9 * theirs.abs().max(1.0);
            if !agree {
                fail(&format!(
                    "{name} differs from Pinocchio on the benchmark states: {ours} vs {theirs}"
                ));
            }
        }
        println!("checksums over all states agree with Pinocchio (rnea, crba, com)");
        let ours = |name: &str| {
            results
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, s)| s.p50_us)
                .unwrap()
        };
        // CRBA: the faster of Pinocchio's two conventions; foot Jacobians: computeJointJacobians
        // plus four getFrameJacobian (what a controller calls to get the same 4 × 3 × 18).
        let crba_pin = p50("crba").min(p50("crba_world"));
        let pairs = [
            ("rnea", ours("rnea"), p50("rnea")),
            ("crba", ours("crba"), crba_pin),
            (
                "foot_jacobians",
                ours("foot_jacobians"),
                p50("foot_jacobians"),
            ),
            (
                "foot_jacobians_vs_joint_jacobians",
                ours("foot_jacobians"),
                p50("joint_jacobians"),
            ),
            ("com", ours("com"), p50("com")),
        ];
        println!(
            "\nPinocchio {} (C++, g++ -O3 -march=native), same states and method:",
            pin["version"].as_str().unwrap_or("?")
        );
        let mut ratio_fields = Vec::new();
        for (name, o, p) in pairs {
            let ratio = o / p;
            println!("{name:<36} ours {o:>8.3} µs  pinocchio {p:>8.3} µs  ratio {ratio:>6.3}");
            ratio_fields.push(format!("\"{name}\":{ratio:.4}"));
        }
        fields.push(("pinocchio", pin.to_string()));
        fields.push((
            "ratio_ours_over_pinocchio",
            format!("{{{}}}", ratio_fields.join(",")),
        ));
    }
    println!("{}", json_line("bench_rbd", &fields));
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tools/ has a parent")
        .to_path_buf()
}

fn run(cmd: &mut Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| fail(&format!("{what}: {e}")));
    if !out.status.success() {
        fail(&format!(
            "{what} failed:\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Builds (once) and runs the C++ Pinocchio benchmark; returns its JSON object.
fn run_pinocchio(configs: &[Sample], samples: usize, batch: usize) -> serde_json::Value {
    let root = repo_root();
    let python = match std::env::var("PYTHON") {
        Ok(p) if !p.is_empty() => p,
        _ => run(
            Command::new("bash").arg(root.join("tools/setup/python_env.sh")),
            "python_env.sh",
        )
        .trim()
        .to_string(),
    };
    let exe = std::env::current_exe().unwrap_or_else(|e| fail(&format!("current_exe: {e}")));
    // <target>/<profile>/bench_rbd → <target>/pinocchio-bench
    let cache = exe
        .parent()
        .and_then(Path::parent)
        .map(|t| t.join("pinocchio-bench"))
        .unwrap_or_else(|| fail("no target dir"));
    std::fs::create_dir_all(&cache)
        .unwrap_or_else(|e| fail(&format!("create {}: {e}", cache.display())));

    let site = run(
        Command::new(&python).args([
            "-c",
            "import sysconfig; print(sysconfig.get_paths()['purelib'])",
        ]),
        "python",
    )
    .trim()
    .to_string();
    let prefix = Path::new(&site).join("cmeel.prefix");
    let eigen = cache.join("eigen/cmeel.prefix/include/eigen3");
    if !eigen.join("Eigen/Core").exists() {
        eprintln!(
            "bench_rbd: installing cmeel-eigen headers into {}",
            cache.display()
        );
        run(
            Command::new(&python)
                .args([
                    "-m",
                    "pip",
                    "install",
                    "--quiet",
                    "--disable-pip-version-check",
                    "--no-deps",
                    "--target",
                ])
                .arg(cache.join("eigen"))
                .arg(format!(
                    "cmeel-eigen=={}",
                    pinned_wheel(&root, "cmeel-eigen")
                )),
            "pip install cmeel-eigen",
        );
    }
    let source = root.join("tools/pinocchio/bench_pinocchio.cpp");
    let binary = cache.join("bench_pinocchio");
    let flags: Vec<String> = [
        "-O3",
        "-march=native",
        "-DNDEBUG",
        "-std=c++17",
        // Pinocchio's exported CMake definitions (its joint variant needs more MPL slots).
        "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
        "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
        "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
        "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([
        format!("-I{}", prefix.join("include").display()),
        format!("-I{}", eigen.display()),
    ])
    .collect();
    let source_text = std::fs::read_to_string(&source)
        .unwrap_or_else(|e| fail(&format!("read {}: {e}", source.display())));
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    source_text.hash(&mut hasher);
    flags.hash(&mut hasher);
    let stamp = format!("{:016x}", hasher.finish());
    let stamp_file = cache.join("bench_pinocchio.stamp");
    if !binary.exists()
        || std::fs::read_to_string(&stamp_file).ok().as_deref() != Some(stamp.as_str())
    {
        eprintln!("bench_rbd: compiling the Pinocchio benchmark (header-only, takes minutes) ...");
        let lib = prefix.join("lib");
        run(
            Command::new("g++")
                .args(&flags)
                .arg(&source)
                .arg(format!("-L{}", lib.display()))
                .arg("-lboost_serialization")
                .arg(format!("-Wl,-rpath,{}", lib.display()))
                .arg("-o")
                .arg(&binary),
            "g++",
        );
        std::fs::write(&stamp_file, &stamp).unwrap_or_else(|e| fail(&format!("write stamp: {e}")));
    }

    let ours = cache.join("configs_project.txt");
    let mut text = format!("{}\n", configs.len());
    for c in configs {
        let row: Vec<String> =
            c.q.iter()
                .chain(c.v.iter())
                .chain(c.a.iter())
                .map(|x| format!("{x:e}"))
                .collect();
        text.push_str(&row.join(" "));
        text.push('\n');
    }
    std::fs::write(&ours, text).unwrap_or_else(|e| fail(&format!("write configs: {e}")));
    run(
        Command::new(&python)
            .arg(root.join("tools/pinocchio/bench_setup.py"))
            .arg(&cache)
            .arg(&ours),
        "bench_setup.py",
    );
    let out = run(
        Command::new(&binary)
            .arg(cache.join("go1_model.txt"))
            .arg(cache.join("configs_pinocchio.txt"))
            .arg(samples.to_string())
            .arg(batch.to_string()),
        "bench_pinocchio",
    );
    let line = out
        .lines()
        .last()
        .unwrap_or_else(|| fail("bench_pinocchio printed nothing"));
    serde_json::from_str(line)
        .unwrap_or_else(|e| fail(&format!("bench_pinocchio output {line:?}: {e}")))
}

/// The version `tools/setup/pins.txt` (the project's one list of installed versions) gives a wheel.
fn pinned_wheel(root: &Path, name: &str) -> String {
    let path = root.join("tools/setup/pins.txt");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| fail(&format!("read {}: {e}", path.display())));
    text.lines()
        .map(|line| line.split_whitespace().collect::<Vec<_>>())
        .find(|words| words.len() >= 3 && words[0] == "wheel" && words[1] == name)
        .map(|words| words[2].to_string())
        .unwrap_or_else(|| fail(&format!("no 'wheel {name}' line in {}", path.display())))
}
