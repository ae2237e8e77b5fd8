//! Every semantic check of a parsed course, in file order; the first failure is reported with its
//! field path.

use crate::error::FieldPath;
use crate::format::{ObstacleSpec, Shape};
use crate::{Course, mount_holds, obstacle_of};
use global_mpc::Obstacle;
use nalgebra::Vector3;

type Check = Result<(), (FieldPath, String)>;

/// How far a robot's base must be from every obstacle at the start and at the goal (m): about half
/// the length of an Aliengo's trunk, so a robot standing there does not start inside it.
pub(crate) const ROBOT_CLEARANCE_M: f64 = 0.3;

fn fail<T>(path: FieldPath, reason: impl Into<String>) -> Result<T, (FieldPath, String)> {
    Err((path, reason.into()))
}

fn finite(path: FieldPath, v: f64) -> Check {
    if v.is_finite() {
        Ok(())
    } else {
        fail(path, format!("must be a finite number, got {v}"))
    }
}

fn positive(path: FieldPath, v: f64) -> Check {
    finite(path.clone(), v)?;
    if v > 0.0 {
        Ok(())
    } else {
        fail(path, format!("must be positive, got {v}"))
    }
}

fn non_negative(path: FieldPath, v: f64) -> Check {
    finite(path.clone(), v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        fail(path, format!("must not be negative, got {v}"))
    }
}

fn all_finite(path: FieldPath, v: &[f64]) -> Check {
    for (k, x) in v.iter().enumerate() {
        finite(path.index(k), *x)?;
    }
    Ok(())
}

fn range(path: FieldPath, r: [f64; 2]) -> Check {
    all_finite(path.clone(), &r)?;
    if r[0] < r[1] {
        Ok(())
    } else {
        fail(
            path,
            format!(
                "[{}, {}] is empty: the first bound must be the lower",
                r[0], r[1]
            ),
        )
    }
}

pub(crate) fn check(course: &Course) -> Check {
    let s = &course.spec;
    let root = FieldPath::default();
    positive(root.key("time_limit_s"), s.time_limit_s)?;
    check_terrain(course)?;
    for (i, o) in s.obstacles.iter().enumerate() {
        check_obstacle(course, root.key("obstacles").index(i), o)?;
    }
    check_payload(course)?;
    check_controller(course)?;
    check_team(course)?;
    check_disturbance(course)?;
    check_target(course)?;
    Ok(())
}

fn check_terrain(course: &Course) -> Check {
    let t = &course.spec.terrain;
    let p = FieldPath::default().key("terrain");
    for (name, list) in [("floors", &t.floors), ("pits", &t.pits)] {
        for (i, f) in list.iter().enumerate() {
            let q = p.key(name).index(i);
            range(q.key("x_m"), f.x_m)?;
            range(q.key("y_m"), f.y_m)?;
            finite(q.key("top_z_m"), f.top_z_m)?;
            positive(q.key("thickness_m"), f.thickness_m)?;
        }
    }
    for (i, st) in t.stones.iter().enumerate() {
        let q = p.key("stones").index(i);
        range(q.key("x_m"), st.x_m)?;
        range(q.key("y_m"), st.y_m)?;
        finite(q.key("top_z_m"), st.top_z_m)?;
        finite(q.key("bottom_z_m"), st.bottom_z_m)?;
        if st.bottom_z_m >= st.top_z_m {
            return fail(q.key("bottom_z_m"), "must be below top_z_m");
        }
    }
    for (i, r) in t.bar_rows.iter().enumerate() {
        let q = p.key("bar_rows").index(i);
        finite(q.key("x_start_m"), r.x_start_m)?;
        if r.count == 0 {
            return fail(q.key("count"), "a row needs at least one bar");
        }
        positive(q.key("width_m"), r.width_m)?;
        non_negative(q.key("gap_m"), r.gap_m)?;
        range(q.key("y_m"), r.y_m)?;
        finite(q.key("top_z_m"), r.top_z_m)?;
        positive(q.key("drop_m"), r.drop_m)?;
    }
    for (i, sl) in t.slopes.iter().enumerate() {
        let q = p.key("slopes").index(i);
        range(q.key("x_m"), sl.x_m)?;
        range(q.key("y_m"), sl.y_m)?;
        all_finite(q.key("z_m"), &sl.z_m)?;
        positive(q.key("thickness_m"), sl.thickness_m)?;
        if (sl.z_m[1] - sl.z_m[0]).abs() >= sl.x_m[1] - sl.x_m[0] {
            return fail(q.key("z_m"), "the slope must stay under 45°");
        }
    }
    for (i, st) in t.stairs.iter().enumerate() {
        let q = p.key("stairs").index(i);
        finite(q.key("x_start_m"), st.x_start_m)?;
        if st.steps == 0 {
            return fail(q.key("steps"), "stairs need at least one step");
        }
        positive(q.key("tread_m"), st.tread_m)?;
        finite(q.key("rise_m"), st.rise_m)?;
        if st.rise_m == 0.0 {
            return fail(q.key("rise_m"), "must not be zero (use a floor)");
        }
        range(q.key("y_m"), st.y_m)?;
        finite(q.key("base_z_m"), st.base_z_m)?;
    }
    let others = !(t.floors.is_empty()
        && t.stones.is_empty()
        && t.bar_rows.is_empty()
        && t.slopes.is_empty()
        && t.stairs.is_empty());
    if let Some(h) = &t.height_map {
        let q = p.key("height_map");
        if others {
            return fail(
                q,
                "a height map is the whole walkable terrain: no floors, stones, bar rows, slopes or stairs with it",
            );
        }
        all_finite(q.key("origin_m"), &h.origin_m)?;
        positive(q.key("resolution_m"), h.resolution_m)?;
        if h.nx < 2 {
            return fail(q.key("nx"), "needs at least 2 cells");
        }
        if h.ny < 2 {
            return fail(q.key("ny"), "needs at least 2 cells");
        }
        if h.heights_m.len() != h.nx * h.ny {
            return fail(
                q.key("heights_m"),
                format!("has {} heights, nx·ny = {}", h.heights_m.len(), h.nx * h.ny),
            );
        }
        all_finite(q.key("heights_m"), &h.heights_m)?;
        if let Some(b) = h.bottom_z_m {
            finite(q.key("bottom_z_m"), b)?;
            if h.heights_m.iter().any(|&z| z <= b) {
                return fail(q.key("bottom_z_m"), "must be below every height");
            }
        }
    } else if !others {
        return fail(
            p,
            "empty terrain: no walkable surface (floors, stones, bar_rows, slopes, stairs or height_map)",
        );
    }
    Ok(())
}

fn check_obstacle(course: &Course, q: FieldPath, o: &ObstacleSpec) -> Check {
    let (needed, name): (&[&'static str], &str) = match o.shape {
        Shape::Box => (&["min_m", "max_m"], "box"),
        Shape::Sphere => (&["center_m", "radius_m"], "sphere"),
        Shape::Bar => (&["from_m", "to_m", "radius_m"], "bar"),
    };
    let present: [(&'static str, bool); 6] = [
        ("min_m", o.min_m.is_some()),
        ("max_m", o.max_m.is_some()),
        ("center_m", o.center_m.is_some()),
        ("from_m", o.from_m.is_some()),
        ("to_m", o.to_m.is_some()),
        ("radius_m", o.radius_m.is_some()),
    ];
    for (key, is) in present {
        match (needed.contains(&key), is) {
            (true, false) => return fail(q.key(key), format!("a {name} needs {key}")),
            (false, true) => return fail(q.key(key), format!("a {name} has no {key}")),
            _ => {}
        }
    }
    for (key, v) in [
        ("min_m", o.min_m),
        ("max_m", o.max_m),
        ("center_m", o.center_m),
        ("from_m", o.from_m),
        ("to_m", o.to_m),
    ] {
        if let Some(v) = v {
            all_finite(q.key(key), &v)?;
        }
    }
    if let Some(r) = o.radius_m {
        positive(q.key("radius_m"), r)?;
    }
    if let (Some(lo), Some(hi)) = (o.min_m, o.max_m) {
        for k in 0..3 {
            if hi[k] <= lo[k] {
                return fail(
                    q.key("max_m").index(k),
                    format!(
                        "the box has no size: max {} is not above min {}",
                        hi[k], lo[k]
                    ),
                );
            }
        }
    }
    if let (Some(a), Some(b)) = (o.from_m, o.to_m)
        && a == b
    {
        return fail(q.key("to_m"), "a bar needs two different ends");
    }
    mount_holds(course, &obstacle_of(o), o.mount).or_else(|why| fail(q.key("mount"), why))
}

/// Points of the team at rest with its rod midpoint at `xy` and heading `yaw`: the two bases, the
/// rod (sampled) and the payload centre, each with the clearance it needs.
fn team_points(course: &Course, xy: [f64; 2], yaw: f64) -> Vec<(Vector3<f64>, f64)> {
    let ground = course.walkable_height_at(xy).unwrap_or(0.0);
    let base = course.base_height_m();
    let c = course.attachment_offsets_m();
    let rod_z = ground + base - c[0][2];
    let centre = Vector3::new(xy[0], xy[1], rod_z);
    let l = course.spec.team.rod.length_m;
    let across = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
    let mut out = Vec::new();
    for (i, sign) in [(0, 1.0), (1, -1.0)] {
        out.push((
            centre + sign * 0.5 * l * across + Vector3::from(c[i]),
            ROBOT_CLEARANCE_M,
        ));
    }
    for k in 0..=10 {
        let s = k as f64 / 10.0 - 0.5;
        out.push((centre + s * l * across, course.rod_radius_m()));
    }
    let p = course.payload();
    let half = p.half_extents.iter().copied().fold(0.0, f64::max);
    out.push((centre - Vector3::new(0.0, 0.0, p.drop_m), half));
    out
}

/// The first obstacle the team overlaps at that pose.
fn overlapping(course: &Course, xy: [f64; 2], yaw: f64) -> Option<usize> {
    let obstacles: Vec<Obstacle> = course.obstacles();
    let points = team_points(course, xy, yaw);
    obstacles.iter().position(|o| {
        points
            .iter()
            .any(|(p, clearance)| o.signed_distance(p).0 < *clearance)
    })
}

fn check_team(course: &Course) -> Check {
    let t = &course.spec.team;
    let q = FieldPath::default().key("team");
    all_finite(q.key("start_xy_m"), &t.start_xy_m)?;
    let r = q.key("rod");
    positive(r.key("length_m"), t.rod.length_m)?;
    positive(r.key("mass_kg"), t.rod.mass_kg)?;
    if let Some(radius) = t.rod.radius_m {
        positive(r.key("radius_m"), radius)?;
    }
    if let Some(c) = t.rod.attachment_offsets_m {
        for (i, ci) in c.iter().enumerate() {
            all_finite(r.key("attachment_offsets_m").index(i), ci)?;
        }
    }
    let bases = course.start_base_positions();
    // The simulator does not collide the robots with each other (nor can the planners keep them
    // apart), so a rod too short for them to stand side by side is refused here: their body
    // boxes (`sim::robot::body_box`) must not overlap across the rod.
    let h = course.base_height_m();
    let half_widths = course
        .robot_kinds()
        .map(|k| sim::robot::body_box(k, h)[1] / 2.0);
    let apart_m =
        ((bases[0][0] - bases[1][0]).powi(2) + (bases[0][1] - bases[1][1]).powi(2)).sqrt();
    let needed_m = half_widths[0] + half_widths[1];
    if apart_m < needed_m {
        return fail(
            r.key("length_m"),
            format!(
                "the robots would stand {apart_m:.3} m apart, closer than their widths allow \
                 ({needed_m:.3} m): their bodies would overlap"
            ),
        );
    }
    for (i, b) in bases.iter().enumerate() {
        if course.walkable_height_at([b[0], b[1]]).is_none() {
            return fail(
                q.key("start_xy_m"),
                format!(
                    "robot {i} would start at ({:.3}, {:.3}), over no walkable surface",
                    b[0], b[1]
                ),
            );
        }
    }
    if let Some(k) = overlapping(course, t.start_xy_m, 0.0) {
        return fail(
            q.key("start_xy_m"),
            format!("the team's start overlaps obstacles[{k}]"),
        );
    }
    Ok(())
}

fn inertia(path: FieldPath, i: [f64; 3]) -> Check {
    for (k, v) in i.iter().enumerate() {
        positive(path.index(k), *v)?;
    }
    // Principal moments of a real body: each at most the sum of the other two.
    for k in 0..3 {
        if i[k] > i[(k + 1) % 3] + i[(k + 2) % 3] {
            return fail(
                path.index(k),
                "no body has these moments: each must be at most the sum of the other two",
            );
        }
    }
    Ok(())
}

fn check_payload(course: &Course) -> Check {
    let p = &course.spec.payload;
    let q = FieldPath::default().key("payload");
    positive(q.key("mass_kg"), p.mass_kg)?;
    if let Some(h) = p.half_extents_m {
        for (k, v) in h.iter().enumerate() {
            positive(q.key("half_extents_m").index(k), *v)?;
        }
    }
    if let Some(d) = p.drop_m {
        finite(q.key("drop_m"), d)?;
    }
    if let Some(i) = p.inertia_kgm2 {
        inertia(q.key("inertia_kgm2"), i)?;
    }
    if let Some(a) = p.assumed {
        let q = q.key("assumed");
        positive(q.key("mass_kg"), a.mass_kg)?;
        if let Some(i) = a.inertia_kgm2 {
            inertia(q.key("inertia_kgm2"), i)?;
        }
    }
    Ok(())
}

fn check_disturbance(course: &Course) -> Check {
    let d = &course.spec.disturbance;
    let q = FieldPath::default().key("disturbance");
    non_negative(q.key("force_n"), d.force_n)?;
    positive(q.key("period_s"), d.period_s)?;
    match (d.min_n, d.max_n) {
        (None, None) => Ok(()),
        (Some(_), None) => fail(q.key("min_n"), "min_n needs max_n"),
        (None, Some(_)) => fail(q.key("max_n"), "max_n needs min_n"),
        (Some(lo), Some(hi)) => {
            if d.force_n != 0.0 {
                return fail(q.key("force_n"), "give either force_n or min_n and max_n");
            }
            all_finite(q.key("min_n"), &lo)?;
            all_finite(q.key("max_n"), &hi)?;
            for k in 0..3 {
                if hi[k] < lo[k] {
                    return fail(q.key("max_n").index(k), "must not be below min_n");
                }
            }
            Ok(())
        }
    }
}

fn check_controller(course: &Course) -> Check {
    let c = &course.spec.controller;
    let q = FieldPath::default().key("controller");
    if let Some(v) = c.base_height_m {
        positive(q.key("base_height_m"), v)?;
    }
    if let Some(v) = c.walking_speed_mps {
        positive(q.key("walking_speed_mps"), v)?;
    }
    if let Some(v) = c.foothold_margin_m {
        non_negative(q.key("foothold_margin_m"), v)?;
    }
    Ok(())
}

fn check_target(course: &Course) -> Check {
    let t = &course.spec.target;
    let q = FieldPath::default().key("target");
    all_finite(q.key("goal_xy_m"), &t.goal_xy_m)?;
    finite(q.key("goal_yaw_rad"), t.goal_yaw_rad)?;
    positive(q.key("tolerance_m"), t.tolerance_m)?;
    for (i, w) in t.waypoints_xy_m.iter().enumerate() {
        all_finite(q.key("waypoints_xy_m").index(i), w)?;
    }
    let goal = t.goal_xy_m;
    let points = team_points(course, goal, t.goal_yaw_rad);
    // The rod midpoint and both robots stand on walkable ground at the goal.
    for (p, _) in points.iter().take(2).chain(points.get(7)) {
        if course.walkable_height_at([p.x, p.y]).is_none() {
            return fail(
                q.key("goal_xy_m"),
                format!(
                    "the team at the goal would stand over no walkable surface at ({:.3}, {:.3})",
                    p.x, p.y
                ),
            );
        }
    }
    if let Some(k) = overlapping(course, goal, t.goal_yaw_rad) {
        return fail(
            q.key("goal_xy_m"),
            format!("the goal is inside obstacles[{k}] (the team at the goal overlaps it)"),
        );
    }
    Ok(())
}
