//! Steps that change nothing in rapier, skipped: rapier is stepped only where a contact
//! is possible.
//!
//! For most of a run the chassis touches nothing, and a rapier step then does nothing the
//! plant has not done already: it carries the chassis along the path the plant integrated
//! (the plant keeps its own f64 pose) and leaves the walls where they are. Such a step is
//! skipped and remembered as a [`Deferred`] step; the next step taken first puts the
//! chassis body where the skipped one would have left it, so rapier goes on from the
//! state it would have been in. The one thing a skipped step would have left that anyone
//! reads is the chassis collider's own f32 pose, which the clearance measures; so the
//! clearance first takes the step it skipped ([`Scene::take_deferred`]), with the inputs
//! it would have had, and gets rapier's own numbers.
//!
//! **Which steps change nothing.** A margin around the chassis is not enough: rapier's
//! broad phase keeps each collider's leaf in a "fat" box, 4 cm larger on every side, and
//! refits it (and finds new pairs, and re-runs the narrow phase on them) only when the
//! collider leaves it; its contact manifolds are kept between refits. A skipped step
//! that rapier would have refitted in leaves a different history, and a later contact
//! comes out differently (a chassis driven into a wall touched it 25 ms later). So a step
//! is skipped only when rapier, stepping it, would change nothing but the chassis' pose:
//! - the chassis' broad-phase box, where the step starts and where it ends (rapier
//!   tests only those two, with no CCD), lies inside its leaf's fat box with
//!   [`SLACK_M`] to spare, so the leaf is not refitted and no pair can start;
//! - the chassis has no pair, so there is no manifold to update and no contact;
//! - the step before did not refit the leaf (nor was it the scene's first step, which
//!   inserts every leaf): a leaf refitted at the end of a step (where rapier moves the
//!   bodies) has its new pairs looked for at the start of the next;
//! - every movable box sleeps (an awake box's sleep timer counts steps, and a resting
//!   box falls asleep 2 s after it stopped).
//!
//! One thing of rapier's does count every step: its broad phase numbers them
//! (`frame_index`), and in a world of more than 16 colliders it re-balances its tree on
//! every eighth; the tree, and with it the order in which pairs are found, would then
//! depend on the steps taken. So a step skipped for good is still counted there, by a
//! broad-phase update with nothing moved, which counts it and does nothing else (the
//! re-balancing, if it falls due, included). It is counted once it is known to be
//! skipped for good (the next step is skipped too, or taken); the step a query takes
//! for real is counted by rapier.
//!
//! Any step may be taken where it could have been skipped; only these are skipped.
//! tests/free_steps.rs holds every figure of worlds that drive into walls to the figures
//! of a scene that takes every step.

use super::Scene;
use rapier2d::parry::bounding_volume::BoundingVolume;
use rapier2d::parry::shape::CompositeShape;
use rapier2d::prelude::*;

/// How far inside its leaf's fat box the chassis' box must stay, m: far above the f32
/// round-off between the end pose as the plant has it and as rapier integrates it
/// (10⁻⁶ m in a room), far below the 4 cm fat margin.
pub(super) const SLACK_M: f32 = 1e-4;

/// A step that was skipped: what it was given.
#[derive(Debug, Clone, Copy)]
pub(super) struct Deferred {
    /// Where the chassis body stood when the step began.
    pub start: Pose,
    /// How the step moves it.
    pub motion: Motion,
    /// Where the step leaves it.
    pub end: Pose,
    /// Simulated time after the step, s.
    pub t: f64,
}

/// How a skipped step moves the chassis.
#[derive(Debug, Clone, Copy)]
pub(super) enum Motion {
    /// A dynamic chassis handed this velocity (m/s, rad/s), then put at `end`; `before`
    /// is the velocity it had when the step began.
    Carried {
        linvel: Vector,
        angvel: f32,
        before: (Vector, f32),
    },
    /// A kinematic chassis placed at `end`.
    Placed,
}

impl Scene {
    /// Where the chassis body stands now, as the steps taken and skipped leave it.
    pub(super) fn chassis_pose_now(&self) -> Pose {
        self.deferred
            .map_or(*self.rigid.bodies[self.chassis_body].position(), |d| d.end)
    }

    /// The chassis body's velocity now (m/s, rad/s), as the steps taken and skipped
    /// leave it.
    pub(super) fn chassis_velocity_now(&self) -> (Vector, f32) {
        match self.deferred {
            Some(Deferred {
                motion: Motion::Carried { linvel, angvel, .. },
                ..
            }) => (linvel, angvel),
            _ => {
                let body = &self.rigid.bodies[self.chassis_body];
                (body.linvel(), body.angvel())
            }
        }
    }

    /// Whether a step that moves the chassis body from `start` to `end` is skipped: it
    /// could change nothing in rapier but the chassis' pose (see the module docs).
    pub(super) fn is_free(&self, start: Pose, end: Pose) -> bool {
        self.skip_free_steps && self.changes_nothing_but_the_chassis(start, end)
    }

    /// Whether rapier, stepping the chassis from `start` to `end`, would change nothing
    /// but its pose (see the module docs).
    pub(super) fn changes_nothing_but_the_chassis(&self, start: Pose, end: Pose) -> bool {
        if !self.every_box_asleep()
            || self.leaf_refitted
            || self
                .rigid
                .narrow_phase
                .contact_pairs_with(self.chassis_collider)
                .next()
                .is_some()
        {
            return false;
        }
        let Some(fat) = self.chassis_leaf() else {
            return false;
        };
        let collider = &self.rigid.colliders[self.chassis_collider];
        let on_body = collider.position_wrt_parent().copied().unwrap_or_default();
        // rapier's broad-phase box: the shape's, loosened by half the prediction distance.
        let loosen = self.rigid.params.prediction_distance() / 2.0 + SLACK_M;
        [start, end].iter().all(|pose| {
            let aabb = collider
                .shape()
                .compute_aabb(&(*pose * on_body))
                .loosened(loosen);
            aabb.mins.is_finite() && aabb.maxs.is_finite() && fat.contains(&aabb)
        })
    }

    /// Whether every movable box sleeps: rapier's step then does nothing to any of them
    /// (an awake box's sleep timer counts steps). The chassis, which never sleeps, is the
    /// only awake body then.
    fn every_box_asleep(&self) -> bool {
        self.movable.is_empty()
            || self
                .rigid
                .islands
                .active_bodies()
                .all(|body| body == self.chassis_body)
    }

    /// The chassis' leaf in rapier's broad phase: its fat box.
    pub(super) fn chassis_leaf(&self) -> Option<Aabb> {
        self.query_pipeline()
            .bvh()
            .leaf_node(self.chassis_collider.into_raw_parts().0)
            .map(|leaf| leaf.aabb())
    }

    /// Skips a step, remembering it.
    pub(super) fn defer(&mut self, step: Deferred) {
        if self.deferred.replace(step).is_some() {
            // The step skipped before this one is skipped for good.
            self.rigid.count_skipped_step();
        }
        self.skipped += 1;
        // A step taken would have found no contact.
        self.in_contact.clear();
    }

    /// Before a step is taken: the chassis body put where a skipped step left it, as that
    /// step would have.
    pub(super) fn catch_up(&mut self) {
        if let Some(d) = self.deferred.take() {
            self.rigid.count_skipped_step();
            let body = &mut self.rigid.bodies[self.chassis_body];
            match d.motion {
                Motion::Carried { linvel, angvel, .. } => {
                    body.set_linvel(linvel, false);
                    body.set_angvel(angvel, false);
                }
                Motion::Placed => {}
            }
            body.set_position(d.end, false);
        }
    }

    /// Takes the step last skipped, if one was, from the state it was skipped in: for a
    /// query that reads where rapier puts the chassis collider.
    pub(super) fn take_deferred(&mut self) {
        let Some(d) = self.deferred.take() else {
            return;
        };
        self.skipped -= 1;
        let body = &mut self.rigid.bodies[self.chassis_body];
        body.set_position(d.start, false);
        match d.motion {
            Motion::Carried {
                linvel,
                angvel,
                before,
            } => {
                body.set_linvel(before.0, false);
                body.set_angvel(before.1, false);
                body.set_linvel(linvel, true);
                body.set_angvel(angvel, true);
                self.step(d.t);
                let body = &mut self.rigid.bodies[self.chassis_body];
                debug_assert!(body.linvel() == linvel && body.angvel() == angvel);
                body.set_position(d.end, false);
            }
            Motion::Placed => {
                body.set_next_kinematic_position(d.end);
                self.step(d.t);
            }
        }
    }
}
