//! The world as rapier holds it: walls and boxes as colliders, the robot's chassis as a
//! body among them, contacts counted as they start.
//!
//! Every plant shares it. The physics and identified plants' chassis is a dynamic body
//! carried along the path they integrate, which walls stop; the kinematic plant's is a
//! kinematic body placed on the exact arc, which pushes movable boxes but is never
//! pushed back. The laser casts its rays here, and
//! the clearance to the nearest obstacle is measured here.

mod free_step;

use crate::pose::{nearest_branch, Pose, Vec2};
use crate::robot::{RobotSpec, GRAVITY};
use rapier2d::parry::query::distance;
use rapier2d::prelude::*;
use std::collections::BTreeSet;

/// A wall or box as a rectangle in the world: what colliders and the laser are built from.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// `walls[i]` or `boxes[i]`, as in the world file, or `map[i]` for a map's.
    pub name: String,
    /// Pose of the rectangle's centre in the world frame (x, y in m, θ in rad).
    pub pose: Pose,
    /// Half its length along its own x and half its width along its own y, m.
    pub half_extents: Vec2,
    /// `Some(mass, friction)` for a movable box.
    pub movable: Option<(f64, f64)>,
    /// Coulomb friction coefficient of its collider against the chassis.
    pub friction: f64,
}

/// A contact that started between the robot and an obstacle.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Collision {
    /// Simulated time, s.
    pub t: f64,
    /// The obstacle, as the world file names it (`walls[2]`).
    pub with: String,
}

/// The scene's contact counters over a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactStats {
    /// Contacts started between the robot and walls or boxes.
    pub collisions: u32,
    /// Largest contact impulse in one rigid-body step, N·s.
    pub peak_impulse_n_s: f64,
    /// Each contact that started, in order.
    pub collision_log: Vec<Collision>,
}

/// What a contact did to a dynamic chassis in one rapier step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChassisContact {
    /// base_link's pose after the step, θ on the branch of the plant's own.
    pub pose: Pose,
    /// The velocity the contacts added to the centre of mass, m/s, and to the yaw rate.
    pub com_dv: Vec2,
    /// The yaw rate the contacts added, rad/s.
    pub dw: f64,
}

/// How the chassis body moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChassisBody {
    /// Moved by forces and contacts (the physics plant).
    Dynamic,
    /// Placed where the plant says (the kinematic plant).
    Kinematic,
}

/// rapier's state, in plain sets with handles (rapier's own style).
pub(crate) struct RigidBodies {
    pipeline: PhysicsPipeline,
    pub(crate) params: IntegrationParameters,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    pub(crate) bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
}

impl RigidBodies {
    fn step(&mut self) {
        self.pipeline.step(
            Vector::ZERO,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
    }

    /// What a skipped step does to the broad phase: rapier counts its steps there
    /// (`frame_index`, which times the tree's periodic re-balancing), and an update with
    /// nothing moved counts one and changes nothing else (free_step.rs).
    pub(super) fn count_skipped_step(&mut self) {
        let mut events = Vec::new();
        self.broad_phase.update(
            &self.params,
            &self.colliders,
            &self.bodies,
            &[],
            &[],
            &mut events,
        );
        debug_assert!(events.is_empty(), "a skipped step found pairs");
    }
}

/// A movable box: its body, floor friction μ, and the radius at which that friction acts
/// against its spin.
struct MovableBox {
    body: RigidBodyHandle,
    mu: f64,
    spin_radius: f64,
}

/// The rapier world of a run: walls and boxes as colliders, the robot's chassis as a
/// body among them, and the contacts counted as they start.
pub struct Scene {
    pub(crate) rigid: RigidBodies,
    pub(crate) chassis_body: RigidBodyHandle,
    chassis_collider: ColliderHandle,
    /// (collider, name as in the world file), walls then boxes.
    obstacles: Vec<(ColliderHandle, String)>,
    movable: Vec<MovableBox>,
    in_contact: BTreeSet<usize>,
    collisions: u32,
    peak_impulse_n_s: f64,
    collision_log: Vec<Collision>,
    /// The last step skipped, as it could change nothing but the chassis' pose (free_step.rs).
    deferred: Option<free_step::Deferred>,
    /// Whether steps that change nothing are skipped: always, but where a test shows
    /// that skipping them changes nothing.
    skip_free_steps: bool,
    /// Rapier steps skipped so far.
    skipped: u64,
    /// Whether the last step taken inserted or refitted the chassis' broad-phase leaf:
    /// rapier then looks for the pairs it may have started in the next step, which must
    /// be taken.
    leaf_refitted: bool,
}

/// A pose as rapier holds it, in single precision.
pub fn to_rapier_pose(p: Pose) -> Pose2 {
    Pose2::new(Vector::new(p.x as f32, p.y as f32), p.theta as f32)
}

impl Scene {
    /// Builds the scene: `obstacles`, and the chassis of `robot` at `start`; rapier steps
    /// `step_s`.
    pub fn new(
        robot: &RobotSpec,
        start: Pose,
        obstacles: &[Obstacle],
        chassis: ChassisBody,
        step_s: f64,
    ) -> Self {
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let body = match chassis {
            ChassisBody::Dynamic => {
                RigidBodyBuilder::dynamic().additional_mass_properties(MassProperties::new(
                    Vector::new(robot.com_x_m as f32, 0.0),
                    robot.mass_kg as f32,
                    robot.inertia() as f32,
                ))
            }
            ChassisBody::Kinematic => RigidBodyBuilder::kinematic_position_based(),
        };
        let chassis_body = bodies.insert(body.pose(to_rapier_pose(start)).can_sleep(false));
        let chassis_collider = colliders.insert_with_parent(
            ColliderBuilder::cuboid((robot.length_m / 2.0) as f32, (robot.width_m / 2.0) as f32)
                .translation(Vector::new(robot.body_offset_x_m as f32, 0.0))
                .density(0.0)
                .friction(0.3)
                .restitution(0.0)
                // A kinematic chassis must still see the walls it drives into.
                .active_collision_types(ActiveCollisionTypes::all()),
            chassis_body,
            &mut bodies,
        );
        let mut named = Vec::new();
        let mut movable = Vec::new();
        for o in obstacles {
            let shape = ColliderBuilder::cuboid(o.half_extents.x as f32, o.half_extents.y as f32)
                .friction(o.friction as f32)
                .restitution(0.0);
            let handle = match o.movable {
                None => colliders.insert(shape.position(to_rapier_pose(o.pose))),
                Some((mass, mu)) => {
                    let body =
                        bodies.insert(RigidBodyBuilder::dynamic().pose(to_rapier_pose(o.pose)));
                    movable.push(MovableBox {
                        body,
                        mu,
                        spin_radius: spin_radius(o),
                    });
                    colliders.insert_with_parent(shape.mass(mass as f32), body, &mut bodies)
                }
            };
            named.push((handle, o.name.clone()));
        }
        let rigid = RigidBodies {
            pipeline: PhysicsPipeline::new(),
            params: IntegrationParameters {
                dt: step_s as f32,
                ..IntegrationParameters::default()
            },
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
        };
        let mut scene = Self {
            rigid,
            chassis_body,
            chassis_collider,
            obstacles: named,
            movable,
            in_contact: BTreeSet::new(),
            collisions: 0,
            peak_impulse_n_s: 0.0,
            collision_log: Vec::new(),
            deferred: None,
            skip_free_steps: true,
            skipped: 0,
            // The leaves the first step inserts have their pairs looked for in the next.
            leaf_refitted: true,
        };
        // rapier fills its broad phase in a step; take one at rest, before the clock
        // starts, so that the first scan sees the walls. Bodies at rest stay at rest.
        scene.rigid.step();
        scene
    }

    /// One rapier step at simulated time `t` (after the step), with floor friction on the
    /// movable boxes; records the contacts that started.
    pub fn step(&mut self, t: f64) {
        self.catch_up();
        let leaf = self.chassis_leaf();
        self.box_floor_friction(f64::from(self.rigid.params.dt));
        self.rigid.step();
        self.record_contacts(t);
        self.leaf_refitted = self.chassis_leaf() != leaf;
    }

    /// Rapier steps skipped so far because they could change nothing (free_step.rs).
    pub fn skipped_steps(&self) -> u64 {
        self.skipped
    }

    /// Steps every time from now on, skipping none that could change nothing: the scene
    /// that tests compare the skipping one with.
    #[doc(hidden)]
    pub fn step_every_time(&mut self) {
        self.skip_free_steps = false;
    }

    /// Floor friction on movable boxes, as the velocity it takes away over a step of `h`.
    ///
    /// A box at rest is only read: friction takes nothing from it, and a body borrowed
    /// mutably is marked as changed, which rapier then goes over at its next step (its
    /// island, its active set). For 10 000 boxes at rest that was most of a step's cost.
    fn box_floor_friction(&mut self, h: f64) {
        for b in &self.movable {
            let body = &self.rigid.bodies[b.body];
            let (v, w) = (body.linvel(), body.angvel());
            if v == Vector::ZERO && w == 0.0 {
                continue;
            }
            let body = &mut self.rigid.bodies[b.body];
            let drop = (b.mu * GRAVITY * h) as f32;
            let speed = v.length();
            body.set_linvel(
                if speed <= drop {
                    Vector::ZERO
                } else {
                    v * (1.0 - drop / speed)
                },
                false,
            );
            let spin_drop = drop / b.spin_radius as f32;
            body.set_angvel(
                if w.abs() <= spin_drop {
                    0.0
                } else {
                    w - spin_drop * w.signum()
                },
                false,
            );
        }
    }

    fn record_contacts(&mut self, t: f64) {
        let mut touching = BTreeSet::new();
        for pair in self
            .rigid
            .narrow_phase
            .contact_pairs_with(self.chassis_collider)
        {
            if !pair.has_any_active_contact() {
                continue;
            }
            let other = if pair.collider1 == self.chassis_collider {
                pair.collider2
            } else {
                pair.collider1
            };
            let Some(index) = self.obstacles.iter().position(|(c, _)| *c == other) else {
                continue;
            };
            self.peak_impulse_n_s = self
                .peak_impulse_n_s
                .max(f64::from(pair.total_impulse_magnitude()));
            touching.insert(index);
            if !self.in_contact.contains(&index) {
                self.collisions += 1;
                self.collision_log.push(Collision {
                    t,
                    with: self.obstacles[index].1.clone(),
                });
            }
        }
        self.in_contact = touching;
    }

    /// Contacts started so far between the robot and walls or boxes.
    pub fn collision_count(&self) -> u32 {
        self.collisions
    }

    /// Collisions and peak impulse so far.
    pub fn stats(&self) -> ContactStats {
        ContactStats {
            collisions: self.collisions,
            peak_impulse_n_s: self.peak_impulse_n_s,
            collision_log: self.collision_log.clone(),
        }
    }

    /// Every collider but the robot's whose box meets the square of half side `reach_m`
    /// around `origin`, with its box loosened by `loosen_m`: all that a ray from there no
    /// longer than `reach_m` could hit, found in one broad-phase query. In the broad
    /// phase's order; a scan takes the nearest hit, which no order changes.
    pub fn colliders_near(
        &self,
        origin: Vector,
        reach_m: f32,
        loosen_m: f32,
    ) -> Vec<(&Collider, rapier2d::parry::bounding_volume::Aabb)> {
        let square = rapier2d::parry::bounding_volume::Aabb::new(
            origin - Vector::splat(reach_m),
            origin + Vector::splat(reach_m),
        );
        let handles: Vec<ColliderHandle> = self
            .query_pipeline()
            .intersect_aabb_conservative(square)
            .map(|(handle, _)| handle)
            .collect();
        handles
            .into_iter()
            .map(|h| {
                let c = &self.rigid.colliders[h];
                (c, c.compute_aabb().loosened(loosen_m))
            })
            .filter(|(_, aabb)| aabb.intersects(&square))
            .collect()
    }

    /// Ray queries against everything but the robot. Built once per use (per scan).
    pub fn query_pipeline(&self) -> QueryPipeline<'_> {
        self.rigid.broad_phase.as_query_pipeline(
            self.rigid.narrow_phase.query_dispatcher(),
            &self.rigid.bodies,
            &self.rigid.colliders,
            QueryFilter::default().exclude_rigid_body(self.chassis_body),
        )
    }

    /// The smallest distance between the chassis and any obstacle, m (0 when touching);
    /// `None` with no obstacle.
    ///
    /// The exact distance (parry's, in f32) is computed only for an obstacle whose
    /// bounding box could be nearer than the nearest found so far: the gap between two
    /// boxes is a lower bound of the distance between what they hold, so an obstacle
    /// whose box gap exceeds the best distance by more than f32's round-off (kept as
    /// `PRUNE_MARGIN_M`) cannot be the minimum, and the minimum is the same number as
    /// over every obstacle. The obstacles are taken from the broad phase, those near the
    /// chassis first (1 m, then 8 m, …): a world of 10 000 boxes that nothing comes near
    /// costs a tree query, not a box test each.
    pub fn clearance(&mut self) -> Option<f64> {
        if self.obstacles.is_empty() {
            return None;
        }
        self.take_deferred();
        let chassis_box = self.rigid.colliders[self.chassis_collider].compute_aabb();
        // Near first: the obstacles whose boxes come within `reach` of the chassis' box,
        // from the broad phase. Any other one's box is farther than `reach` on some axis,
        // so if the nearest found is nearer than `reach` (less the round-off margin), it
        // is the nearest of all, the same number.
        let mut reach = FIRST_REACH_M;
        while reach <= LAST_REACH_M {
            let near = chassis_box.loosened(reach as f32);
            let handles: Vec<ColliderHandle> = self
                .query_pipeline()
                .intersect_aabb_conservative(near)
                .map(|(handle, _)| handle)
                .collect();
            if let Some(best) = self.nearest_of(&chassis_box, handles) {
                if best + PRUNE_MARGIN_M <= reach {
                    return Some(best);
                }
            }
            reach *= 8.0;
        }
        // None in a world with nothing to clear (it was +inf, which JSON writes as null,
        // and a replay then read as not measured).
        let all: Vec<ColliderHandle> = self.obstacles.iter().map(|(h, _)| *h).collect();
        self.nearest_of(&chassis_box, all)
    }

    /// The smallest distance between the chassis and the colliders `handles`, m.
    fn nearest_of(
        &self,
        chassis_box: &rapier2d::parry::bounding_volume::Aabb,
        handles: Vec<ColliderHandle>,
    ) -> Option<f64> {
        let chassis = &self.rigid.colliders[self.chassis_collider];
        let mut best: Option<f64> = None;
        for handle in handles {
            let o = &self.rigid.colliders[handle];
            if let Some(b) = best {
                if boxes_farther_than(chassis_box, &o.compute_aabb(), b + PRUNE_MARGIN_M) {
                    continue;
                }
            }
            if let Ok(d) = distance(chassis.position(), chassis.shape(), o.position(), o.shape()) {
                let d = f64::from(d.distance);
                best = Some(best.map_or(d, |b| b.min(d)));
            }
        }
        best
    }

    /// Every obstacle's current pose (movable boxes move), in the world file's order.
    pub fn obstacle_poses(&self) -> Vec<Pose> {
        self.obstacles
            .iter()
            .map(|(handle, _)| {
                let p = self.rigid.colliders[*handle].position();
                Pose::new(
                    f64::from(p.translation.x),
                    f64::from(p.translation.y),
                    f64::from(p.rotation.angle()),
                )
            })
            .collect()
    }

    /// Moves a dynamic chassis from base_link pose `before` (at the last rapier step) to
    /// `after` over one rapier step (its centre of mass `com_x_m` ahead of base_link), and
    /// lets rapier resolve contacts; `t` is the time after the step. `None`: nothing
    /// touched the chassis, and it stands exactly at `after`.
    ///
    /// The chassis is handed the velocity that carries it along the path the plant
    /// integrated (displacement / step); whatever velocity the contacts took away comes
    /// back as `com_dv` and `dw`, for the plant to take out of its own state.
    pub fn drive_chassis(
        &mut self,
        before: Pose,
        after: Pose,
        com_x_m: f64,
        t: f64,
    ) -> Option<ChassisContact> {
        let h = f64::from(self.rigid.params.dt);
        let com = |world_from_base: Pose| world_from_base.transform_point(Vec2::new(com_x_m, 0.0));
        let (b, a) = (com(before), com(after));
        let set_linvel = Vector::new(((a.x - b.x) / h) as f32, ((a.y - b.y) / h) as f32);
        let set_angvel = ((after.theta - before.theta) / h) as f32;
        let (start, end) = (self.chassis_pose_now(), to_rapier_pose(after));
        if self.is_free(start, end) {
            self.defer(free_step::Deferred {
                start,
                motion: free_step::Motion::Carried {
                    linvel: set_linvel,
                    angvel: set_angvel,
                    before: self.chassis_velocity_now(),
                },
                end,
                t,
            });
            return None;
        }
        // Before this step's velocity is set: catching up sets the skipped step's.
        self.catch_up();
        {
            let body = &mut self.rigid.bodies[self.chassis_body];
            body.set_linvel(set_linvel, true);
            body.set_angvel(set_angvel, true);
        }
        self.step(t);
        let body = &mut self.rigid.bodies[self.chassis_body];
        let dv = body.linvel() - set_linvel;
        let dw = f64::from(body.angvel() - set_angvel);
        if dv == Vector::ZERO && dw == 0.0 {
            // rapier moved it exactly as integrated, up to f32 round-off. Keep the plant's
            // f64 pose, and keep rapier on it, so that free motion does not pick up f32
            // drift (≈ 1 mm over a 25 s circle otherwise).
            body.set_position(to_rapier_pose(after), false);
            return None;
        }
        let p = body.position();
        Some(ChassisContact {
            pose: Pose::new(
                f64::from(p.translation.x),
                f64::from(p.translation.y),
                nearest_branch(f64::from(p.rotation.angle()), after.theta),
            ),
            com_dv: Vec2::new(f64::from(dv.x), f64::from(dv.y)),
            dw,
        })
    }

    /// Places a kinematic chassis for the next step.
    pub fn place_chassis(&mut self, pose_in_world: Pose) {
        self.catch_up();
        self.rigid.bodies[self.chassis_body]
            .set_next_kinematic_position(to_rapier_pose(pose_in_world));
    }

    /// Moves a kinematic chassis to `pose_in_world` over one rapier step; `t` is the time
    /// after the step. (`place_chassis` then `step`, but for a step nothing can touch,
    /// which is skipped.)
    pub fn carry_kinematic(&mut self, pose_in_world: Pose, t: f64) {
        let (start, end) = (self.chassis_pose_now(), to_rapier_pose(pose_in_world));
        if self.is_free(start, end) {
            self.defer(free_step::Deferred {
                start,
                motion: free_step::Motion::Placed,
                end,
                t,
            });
            return;
        }
        self.place_chassis(pose_in_world);
        self.step(t);
    }
}

/// The radius at which floor friction acts against a box's spin: the mean distance of a
/// rectangle's points from its centre, roughly (a + b)/3 for half sides a, b.
fn spin_radius(o: &Obstacle) -> f64 {
    (o.half_extents.x + o.half_extents.y) / 3.0
}

/// The first reach `Scene::clearance` looks within, m: most rooms' nearest wall.
const FIRST_REACH_M: f64 = 1.0;
/// The last: beyond it the clearance takes every obstacle.
const LAST_REACH_M: f64 = 5000.0;

/// How much farther than the nearest obstacle a box gap must be for `Scene::clearance` to
/// skip the obstacle, m: far above f32's round-off of a distance in a room (10⁻⁶ m at
/// 10 m), far below any distance that matters.
const PRUNE_MARGIN_M: f64 = 1e-4;

/// Whether two axis-aligned boxes are farther apart than `limit`, m (compared squared:
/// this runs for every obstacle at every sample).
fn boxes_farther_than(
    a: &rapier2d::parry::bounding_volume::Aabb,
    b: &rapier2d::parry::bounding_volume::Aabb,
    limit: f64,
) -> bool {
    let gap = |a_min: f32, a_max: f32, b_min: f32, b_max: f32| {
        f64::from((b_min - a_max).max(a_min - b_max).max(0.0))
    };
    let (gx, gy) = (
        gap(a.mins.x, a.maxs.x, b.mins.x, b.maxs.x),
        gap(a.mins.y, a.maxs.y, b.mins.y, b.maxs.y),
    );
    gx * gx + gy * gy > limit * limit
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clearance over every obstacle, with no pruning: what `clearance` must equal.
    fn brute_force(scene: &Scene) -> Option<f64> {
        let chassis = &scene.rigid.colliders[scene.chassis_collider];
        scene
            .obstacles
            .iter()
            .filter_map(|(handle, _)| {
                let o = &scene.rigid.colliders[*handle];
                distance(chassis.position(), chassis.shape(), o.position(), o.shape())
                    .ok()
                    .map(|d| f64::from(d.distance))
            })
            .reduce(f64::min)
    }

    #[test]
    fn the_pruned_clearance_is_the_minimum_over_every_obstacle() {
        use rand_chacha::rand_core::SeedableRng;
        use rand_distr::{Distribution, Uniform};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut uniform = |a: f64, b: f64| Uniform::new(a, b).unwrap().sample(&mut rng);
        let robot = RobotSpec::default();
        // Boxes of every size and angle, some near each other at equal distances
        // (a grid), some anywhere; the chassis at many poses among them.
        let mut obstacles = Vec::new();
        for i in 0..400 {
            let (x, y) = if i < 100 {
                (f64::from(i % 10) - 4.5, f64::from(i / 10) - 4.5)
            } else {
                (uniform(-20.0, 20.0), uniform(-20.0, 20.0))
            };
            obstacles.push(Obstacle {
                name: format!("boxes[{i}]"),
                pose: Pose::new(x * 2.0, y * 2.0, uniform(-3.0, 3.0)),
                half_extents: Vec2::new(uniform(0.05, 0.6), uniform(0.05, 0.6)),
                movable: None,
                friction: 0.5,
            });
        }
        let mut scene = Scene::new(
            &robot,
            Pose::new(0.3, 0.7, 0.0),
            &obstacles,
            ChassisBody::Kinematic,
            0.005,
        );
        let mut distinct = std::collections::BTreeSet::new();
        for k in 0..500 {
            let pose = Pose::new(
                uniform(-25.0, 25.0),
                uniform(-25.0, 25.0),
                uniform(-3.2, 3.2),
            );
            // A kinematic chassis goes where it is placed at the next step.
            scene.place_chassis(pose);
            scene.step(f64::from(k) * 0.005);
            let (pruned, all) = (scene.clearance(), brute_force(&scene));
            assert_eq!(
                pruned.map(f64::to_bits),
                all.map(f64::to_bits),
                "at {pose:?}"
            );
            distinct.insert(all.map(f64::to_bits));
        }
        // The chassis really moved among them: the clearance took many values.
        assert!(distinct.len() > 400, "{} clearances", distinct.len());
    }

    #[test]
    fn a_sliding_box_stops_where_floor_friction_says_and_then_sleeps() {
        let (mu, v0, h) = (0.5, 0.6_f32, 0.005);
        let obstacles = [Obstacle {
            name: "boxes[0]".into(),
            pose: Pose::new(5.0, 0.0, 0.0),
            half_extents: Vec2::new(0.2, 0.2),
            movable: Some((3.0, mu)),
            friction: 0.5,
        }];
        let robot = RobotSpec::default();
        let mut scene = Scene::new(
            &robot,
            Pose::new(0.0, 0.0, 0.0),
            &obstacles,
            ChassisBody::Kinematic,
            h,
        );
        let handle = scene.movable[0].body;
        scene.rigid.bodies[handle].set_linvel(Vector::new(v0, 0.0), true);
        // 4 s: the slide takes v0/(μ g) = 0.12 s, rapier puts a body at rest to sleep
        // after 2 s of it.
        for k in 1..=800 {
            scene.step(f64::from(k) * h);
        }
        let body = &scene.rigid.bodies[handle];
        // v0²/(2 μ g), to within the one step's travel that the discrete slide adds.
        let slide = f64::from(v0 * v0) / (2.0 * mu * GRAVITY);
        let travelled = f64::from(body.translation().x) - 5.0;
        assert!(
            (travelled - slide).abs() < f64::from(v0) * h,
            "slid {travelled} m, not {slide} m"
        );
        assert_eq!(body.linvel(), Vector::ZERO);
        // At rest, it is put to sleep and costs a step nothing more.
        assert!(body.is_sleeping(), "a box at rest for 3.9 s is awake");
    }
}
