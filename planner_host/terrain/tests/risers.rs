//! A foothold keeps clear of the foot of a riser: a shank leaving the foot at about 45° meets
//! the top edge of a riser closer than its height (issue 16, the stairs of course (e)).

use terrain::{ConvexRegion, SafeRegions, TerrainBox, largest_riser_m, riser_clearance_m};

/// The top face of a box over `x` × `y` (m) at height `z` (m), as the scenarios' surfaces are.
fn top(x: [f64; 2], y: [f64; 2], z: f64) -> ConvexRegion {
    let b = TerrainBox::from_bounds(x[0], x[1], y[0], y[1], z - 0.1, z);
    SafeRegions::from_boxes(&[b], 0.0).unwrap().regions()[0].clone()
}

/// x-extent of a region's polygon, m.
fn x_range(r: &ConvexRegion) -> [f64; 2] {
    let xs = r.boundary.iter().map(|p| p.x);
    [
        xs.clone().fold(f64::INFINITY, f64::min),
        xs.fold(f64::NEG_INFINITY, f64::max),
    ]
}

#[test]
fn a_tread_below_a_landing_keeps_footholds_clear_of_the_riser() {
    let margin = 0.05;
    let landing = top([3.5, 5.0], [-1.5, 1.5], 0.27);
    let tread = top([5.0, 5.3], [-1.5, 1.5], 0.18);
    let floor = top([5.3, 7.0], [-1.5, 1.5], 0.18 - 0.09);
    let regions = SafeRegions::from_polygons(vec![landing, tread, floor], margin).unwrap();
    let [l, t, f] = [0, 1, 2].map(|i| x_range(&regions.regions()[i]));
    let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
    // The landing has only drops around it: the plain margin on every side.
    assert!(
        near(l[0], 3.5 + margin) && near(l[1], 5.0 - margin),
        "{l:?}"
    );
    // The tread: the riser up to the landing behind it, a drop in front.
    let rise = 0.27 - 0.18;
    assert!(near(riser_clearance_m(rise), rise));
    assert!(near(t[0], 5.0 + margin + rise), "{t:?}");
    assert!(near(t[1], 5.3 - margin), "{t:?}");
    // The floor below the tread likewise.
    assert!(near(f[0], 5.3 + margin + 0.09), "{f:?}");
    // The sides (y) of every region keep the plain margin: no riser there.
    for r in regions.regions() {
        let ys = r.boundary.iter().map(|p| p.y);
        let y_min = ys.clone().fold(f64::INFINITY, f64::min);
        assert!(near(y_min, -1.5 + margin), "{y_min}");
    }
}

#[test]
fn a_tread_too_narrow_for_the_riser_clearance_keeps_the_plain_margin() {
    let margin = 0.05;
    let landing = top([3.5, 5.0], [-1.0, 1.0], 0.5);
    // 0.3 m deep under a 0.3 m riser: 0.05 + 0.3 + 0.05 leaves nothing.
    let tread = top([5.0, 5.3], [-1.0, 1.0], 0.2);
    let regions = SafeRegions::from_polygons(vec![landing, tread], margin).unwrap();
    assert_eq!(regions.len(), 2);
    let t = x_range(&regions.regions()[1]);
    assert!(
        (t[0] - 5.05).abs() < 1e-9 && (t[1] - 5.25).abs() < 1e-9,
        "{t:?}"
    );
}

#[test]
fn stones_across_a_gap_are_no_risers() {
    // A higher stone 0.15 m away across a gap is not a riser: the shank swings over the gap.
    let low = top([0.0, 0.45], [-1.0, 1.0], 0.0);
    let high = top([0.6, 1.05], [-1.0, 1.0], 0.1);
    let regions = SafeRegions::from_polygons(vec![low, high], 0.05).unwrap();
    let x = x_range(&regions.regions()[0]);
    assert!((x[1] - 0.40).abs() < 1e-9, "{x:?}");
}

#[test]
fn the_largest_riser_is_the_tallest_step_between_adjoining_surfaces() {
    let landing = top([3.5, 5.0], [-1.5, 1.5], 0.27);
    let tread = top([5.0, 5.3], [-1.5, 1.5], 0.18);
    let floor = top([5.3, 7.0], [-1.5, 1.5], 0.0);
    let stairs = [landing, tread, floor];
    assert!((largest_riser_m(&stairs) - 0.18).abs() < 1e-9);
    // Stones of equal height across gaps, or one floor: no riser.
    let stones = [
        top([0.0, 0.45], [-1.0, 1.0], 0.0),
        top([0.6, 1.05], [-1.0, 1.0], 0.0),
    ];
    assert_eq!(largest_riser_m(&stones), 0.0);
    assert_eq!(largest_riser_m(&stones[..1]), 0.0);
}
