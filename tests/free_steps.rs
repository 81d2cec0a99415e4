//! Skipping the rapier steps that could change nothing (src/scene/free_step.rs) changes
//! nothing: every sample and every figure of a run, bit for bit, is that of the same run
//! with every step taken, in worlds that drive into walls, brush past them and thread
//! doors, on every plant with a chassis; and steps are really skipped.

use tracksim::sim::{Observer, Sample, Sim, SimOptions, SimState};
use tracksim::world::{self, Overrides, PlantName, World};

/// Counts the steps the scene skipped, read at each sample.
#[derive(Default)]
struct Skipped(u64);

impl Observer for Skipped {
    fn on_sample(&mut self, _: &Sample, state: &SimState) {
        self.0 = state.scene().map_or(0, |s| s.skipped_steps());
    }
}

/// Every sample (Debug, which prints every f64 exactly) and the counters of a run.
fn fingerprint(world: &World, every_step: bool) -> (String, u64) {
    let options = SimOptions {
        every_rigid_body_step: every_step,
        ..SimOptions::default()
    };
    let mut skipped = Skipped::default();
    let trace = Sim::with_options(world, options).unwrap().run(&mut skipped);
    (
        format!("{:?}\n{:?}", trace.samples, trace.counters),
        skipped.0,
    )
}

fn same_either_way(world: &World, label: &str) -> u64 {
    let (skipping, skipped) = fingerprint(world, false);
    let (every, none) = fingerprint(world, true);
    assert_eq!(none, 0, "{label}: the reference skipped steps");
    assert!(skipping == every, "{label}: the runs differ");
    skipped
}

fn with(world: &World, plant: PlantName, seed: u64) -> World {
    world
        .clone()
        .with_overrides(&Overrides {
            plant: Some(plant),
            seed: Some(seed),
            ..Overrides::default()
        })
        .unwrap()
}

const PLANTS: [PlantName; 3] = [
    PlantName::PHYSICS,
    PlantName::KINEMATIC,
    PlantName::IDENTIFIED,
];

#[test]
fn a_world_with_a_movable_box_comes_out_the_same_with_steps_skipped() {
    // The box is pushed before it falls asleep, and into the wall: the steps of its push
    // are all taken. The strewn worlds below hold boxes that sleep before they are met.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/worlds/push_box.toml");
    let base = world::load(path).unwrap();
    for plant in PLANTS {
        same_either_way(&with(&base, plant.clone(), 0), &format!("push_box {plant}"));
        let report = tracksim::run::run(&with(&base, plant.clone(), 0))
            .unwrap()
            .report;
        assert!(report.collisions >= 1, "{plant}: the box was not met");
    }
}

#[test]
fn a_box_met_after_it_fell_asleep_comes_out_the_same_with_steps_skipped() {
    // push_box with the box 1 m further: met at about 4.5 s, 2.5 s after it slept.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/worlds/push_box.toml");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("center = [1.2, 0.0]", "center = [2.2, 0.0]");
    let base = world::parse("push_box_later", "push_box_later.toml", &text).unwrap();
    assert_eq!(base.obstacles()[1].pose.x, 2.2);
    for plant in PLANTS {
        let w = with(&base, plant.clone(), 0);
        let skipped = same_either_way(&w, &format!("push_box_later {plant}"));
        // Skipped while the box slept, before the robot reached it.
        assert!(skipped > 300, "{plant}: {skipped} skipped");
        let report = tracksim::run::run(&w).unwrap().report;
        assert!(report.collisions >= 1, "{plant}: the box was not met");
    }
}

#[test]
fn the_lab_and_its_door_come_out_the_same_with_steps_skipped() {
    let lab = world::load("lab").unwrap();
    for plant in PLANTS {
        for seed in [0, 7] {
            let skipped = same_either_way(
                &with(&lab, plant.clone(), seed),
                &format!("lab {plant} {seed}"),
            );
            assert!(skipped > 5000, "{plant} {seed}: {skipped} skipped");
        }
    }
}

/// A line that runs the robot into a corner at 40°, so that it meets two walls at
/// once and scrapes along them, with a box it brushes on the way.
const CORNER: &str = r#"
duration = 14.0
[start]
x = 0.0
y = 0.0
theta = 0.7
[reference.line]
a = [0.0, 0.0]
b = [3.0, 2.5]
vref = 0.45
[tracker]
kx = 0.9
ky = 0.9
ktheta = 0.9
to = 0.1
[[walls]]
from = [2.2, -1.0]
to = [2.2, 3.0]
thickness = 0.1
[[walls]]
from = [-1.0, 1.6]
to = [2.2, 1.6]
thickness = 0.1
[[boxes]]
center = [0.9, 0.2]
size = [0.3, 0.3]
angle = 0.4
"#;

#[test]
fn a_corner_met_on_two_walls_at_once_comes_out_the_same_with_steps_skipped() {
    let dir = std::env::temp_dir().join(format!("tracksim-free-steps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("corner.toml");
    std::fs::write(&path, CORNER).unwrap();
    let base = world::load(path.to_str().unwrap()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    for plant in PLANTS {
        let w = with(&base, plant.clone(), 3);
        let skipped = same_either_way(&w, &format!("corner {plant}"));
        assert!(skipped > 50, "{plant}: {skipped} skipped");
        let report = tracksim::run::run(&w).unwrap().report;
        assert!(report.collisions >= 1, "{plant}: the corner was not met");
    }
}

/// A world of a few walls and boxes strewn about a random line through them.
fn strewn(rng: &mut rand_chacha::ChaCha8Rng) -> String {
    use rand_distr::{Distribution, Uniform};
    let mut u = |a: f64, b: f64| Uniform::new(a, b).unwrap().sample(rng);
    let heading = u(-3.1, 3.1);
    let (bx, by) = (4.0 * heading.cos(), 4.0 * heading.sin());
    let mut world = format!(
        "duration = 12.0\n[start]\nx = 0.0\ny = 0.0\ntheta = {}\n\
         [reference.line]\na = [0.0, 0.0]\nb = [{bx}, {by}]\nvref = {}\n\
         [tracker]\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n",
        heading + u(-0.5, 0.5),
        u(0.2, 0.7)
    );
    for _ in 0..(u(1.0, 7.0) as usize) {
        let (s, w) = (u(0.5, 3.5), u(-1.0, 1.0));
        let (cx, cy) = (s * bx / 4.0 - w * by / 4.0, s * by / 4.0 + w * bx / 4.0);
        let a = u(-3.1, 3.1);
        let l = u(0.3, 2.5);
        world += &format!(
            "[[walls]]\nfrom = [{}, {}]\nto = [{}, {}]\nthickness = {}\n",
            cx - l * a.cos(),
            cy - l * a.sin(),
            cx + l * a.cos(),
            cy + l * a.sin(),
            u(0.05, 0.3)
        );
    }
    for _ in 0..(u(0.0, 7.0) as usize) {
        let (s, w) = (u(0.5, 3.5), u(-0.8, 0.8));
        world += &format!(
            "[[boxes]]\ncenter = [{}, {}]\nsize = [{}, {}]\nangle = {}\n",
            s * bx / 4.0 - w * by / 4.0,
            s * by / 4.0 + w * bx / 4.0,
            u(0.1, 0.8),
            u(0.1, 0.8),
            u(-3.0, 3.0)
        );
        // A third of them movable: pushed, or asleep before they are met.
        if u(0.0, 1.0) < 0.35 {
            world += &format!("movable = true\nmass_kg = {}\n", u(1.0, 8.0));
        }
    }
    // Half the worlds hold more than 16 colliders, where rapier's broad phase re-balances
    // its tree by its count of steps: 5 to 30 more boxes about the line and beyond it.
    if u(0.0, 1.0) < 0.5 {
        for _ in 0..(u(5.0, 31.0) as usize) {
            world += &format!(
                "[[boxes]]\ncenter = [{}, {}]\nsize = [{}, {}]\n",
                u(-8.0, 8.0),
                u(-8.0, 8.0),
                u(0.1, 0.6),
                u(0.1, 0.6)
            );
            if u(0.0, 1.0) < 0.5 {
                world += "movable = true\n";
            }
        }
    }
    world
}

/// How many random worlds the test below runs: 30, or `TRACKSIM_STREWN_WORLDS`.
fn strewn_worlds() -> usize {
    std::env::var("TRACKSIM_STREWN_WORLDS")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(30)
}

#[test]
fn random_worlds_of_walls_and_boxes_come_out_the_same_with_steps_skipped() {
    use rand_chacha::rand_core::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
    let dir = std::env::temp_dir().join(format!("tracksim-strewn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mut skipped_total, mut collisions) = (0, 0);
    let mut k = 0;
    let (worlds, mut large) = (strewn_worlds(), 0);
    let (mut with_movable, mut skipped_with_movable) = (0, 0);
    while k < worlds {
        let text = strewn(&mut rng);
        let path = dir.join(format!("strewn-{k}.toml"));
        std::fs::write(&path, &text).unwrap();
        // A wall across the start is refused; strew again.
        let Ok(base) = world::load(path.to_str().unwrap()) else {
            continue;
        };
        large += usize::from(base.obstacles().len() > 15);
        let plant = PLANTS[k % 3].clone();
        let w = with(&base, plant.clone(), k as u64);
        let skipped = same_either_way(&w, &format!("strewn {k} {plant}:\n{text}"));
        skipped_total += skipped;
        if base.obstacles().iter().any(|o| o.movable.is_some()) {
            (with_movable, skipped_with_movable) =
                (with_movable + 1, skipped_with_movable + skipped);
        }
        collisions += tracksim::run::run(&w).unwrap().report.collisions;
        k += 1;
    }
    std::fs::remove_dir_all(&dir).unwrap();
    // They were worlds that the robot hits and that skip steps.
    assert!(collisions >= 15, "{collisions} collisions");
    assert!(
        large >= worlds / 4,
        "{large} worlds of more than 16 colliders"
    );
    assert!(skipped_total > 2000, "{skipped_total} skipped");
    // Some held movable boxes, and skipped steps once they slept.
    assert!(
        with_movable >= worlds / 4,
        "{with_movable} worlds with movable boxes"
    );
    assert!(
        skipped_with_movable > 1000,
        "{skipped_with_movable} skipped beside movable boxes"
    );
    eprintln!("{skipped_total} skipped, {skipped_with_movable} in {with_movable} worlds with movable boxes, {collisions} collisions");
}
