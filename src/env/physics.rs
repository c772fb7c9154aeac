//! The walker's rapier2d world: settings, bodies, joints, motors and contacts.
//!
//! One [`PhysicsWorld`] holds the terrain (one fixed body: the ground as a single two-sided
//! polyline plus the hardcore obstacles) and the robot (hull, two thighs, two shins, four
//! revolute joints). Box2D → rapier choices are explained in `docs/PHYSICS.md`; every one of
//! them is a field of [`PhysicsSettings`] so that the choice can be measured.

use rapier2d::prelude::*;

pub use super::physics_settings::{PhysicsSettings, PHYSICS_KNOBS};
use super::randomization::Perturbation;
use super::terrain::{Terrain, FRICTION, SCALE};

pub const MOTORS_TORQUE: f32 = 80.0;
pub const SPEED_HIP: f32 = 4.0;
pub const SPEED_KNEE: f32 = 6.0;
pub const LEG_DOWN: f32 = -8.0 / SCALE as f32;
pub const LEG_W: f32 = 8.0 / SCALE as f32;
pub const LEG_H: f32 = 34.0 / SCALE as f32;
/// The shin is narrower than the thigh (`LEG_W`).
pub const SHIN_W: f32 = 0.8 * LEG_W;
/// Hull pentagon in pixels (divide by SCALE), as `HULL_POLY` in Gymnasium.
pub const HULL_POLY: [[f32; 2]; 5] = [[-30.0, 9.0], [6.0, 9.0], [34.0, 1.0], [34.0, -8.0], [-30.0, -8.0]];
pub const HULL_DENSITY: f32 = 5.0;
pub const HULL_FRICTION: f32 = 0.1;
pub const LEG_DENSITY: f32 = 1.0;
/// Box2D's default fixture friction; the legs never set theirs.
pub const LEG_FRICTION: f32 = 0.2;
pub const GRAVITY: f32 = -10.0;
pub const FPS: f32 = 50.0;
/// Box2D's reference angles of the four joints (pybox2d fills in `bodyB.angle − bodyA.angle`).
pub const JOINT_REF: [f32; 4] = [-0.05, 0.0, 0.05, 0.0];
pub const HIP_LIMITS: [f32; 2] = [-0.8, 1.1];
pub const KNEE_LIMITS: [f32; 2] = [-1.6, -0.1];
/// Box2D's angular slop (`b2_angularSlop`, 2°): it corrects a joint limit only beyond it, so a
/// joint held against its limit rests this far past it (`PhysicsSettings::limit_slop`).
pub const BOX2D_ANGULAR_SLOP: f32 = 0.0349;

/// Joint `j`'s limits (hip 0, knee 0, hip 1, knee 1), in Box2D's convention (child − parent −
/// reference, as [`WalkerWorld::joint`] reads it).
pub fn joint_limits(j: usize) -> [f32; 2] {
    if j % 2 == 0 {
        HIP_LIMITS
    } else {
        KNEE_LIMITS
    }
}

const TERRAIN_GROUP: Group = Group::GROUP_1;
const ROBOT_GROUP: Group = Group::GROUP_6;

/// Planar pose of a body origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPose {
    pub x: f32,
    pub y: f32,
    pub angle: f32,
}

/// One body's full planar state: origin x, y, angle, centre-of-mass velocity x, y, angular
/// velocity (the quantities Box2D's `b2Body` exposes).
pub type BodyState = [f32; 6];

/// A starting state of the robot: the hull's pose and CoM velocity, and the four joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotState {
    pub hull: BodyPose,
    pub hull_linvel: [f32; 2],
    pub hull_angvel: f32,
    /// Box2D joint angles (relative to the reference angles): hip −1, knee −1, hip +1, knee +1.
    pub joint_angles: [f32; 4],
    pub joint_speeds: [f32; 4],
}

/// Handles of the robot's bodies and colliders. Leg −1 is `legs[0..2]`, leg +1 is `legs[2..4]`;
/// in each pair the thigh comes first.
#[derive(Clone, Debug)]
pub struct Robot {
    pub hull: RigidBodyHandle,
    pub legs: [RigidBodyHandle; 4],
    pub joints: [ImpulseJointHandle; 4],
    pub hull_collider: ColliderHandle,
    pub leg_colliders: [ColliderHandle; 4],
}

/// The rapier world of one episode.
pub struct WalkerWorld {
    pub world: PhysicsWorld,
    pub robot: Robot,
    settings: PhysicsSettings,
    /// This episode's factors on the nominal physics.
    perturbation: Perturbation,
}

fn rot(angle: f32, v: [f32; 2]) -> [f32; 2] {
    let (s, c) = (libm::sinf(angle), libm::cosf(angle));
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

fn add(a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

fn sub(a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Velocity of a point at offset `r` from a point moving with `v`, on a body spinning at `w`.
fn carry(v: [f32; 2], w: f32, r: [f32; 2]) -> [f32; 2] {
    [v[0] - w * r[1], v[1] + w * r[0]]
}

impl Robot {
    /// The shins' colliders (leg −1, leg +1): the ones whose ground contact is observed.
    pub fn shins(&self) -> [ColliderHandle; 2] {
        [self.leg_colliders[1], self.leg_colliders[3]]
    }
}

impl WalkerWorld {
    /// Builds terrain and robot. The robot is placed by forward kinematics from `state`, so the
    /// joints start consistent (no joint error for rapier to fix with velocity bias).
    pub fn new(settings: &PhysicsSettings, terrain: &Terrain, state: &RobotState, p: Perturbation) -> Self {
        let lift = spawn_lift(state, p.leg_length);
        let state = &RobotState { hull: BodyPose { y: state.hull.y + lift, ..state.hull }, ..*state };
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, GRAVITY);
        world.integration_parameters = settings.integration_parameters();
        if let Some([substeps, pgs]) = p.solver {
            world.integration_parameters.num_solver_iterations = substeps;
            world.integration_parameters.num_internal_pgs_iterations = pgs;
        }
        if let Some([natural_frequency, damping_ratio]) = p.ground {
            world.integration_parameters.static_contact_softness =
                SpringCoefficients { natural_frequency, damping_ratio };
        }
        let rule = settings.friction_rule();
        let terrain_groups = InteractionGroups::new(TERRAIN_GROUP, Group::ALL, InteractionTestMode::And);
        let robot_groups = InteractionGroups::new(ROBOT_GROUP, TERRAIN_GROUP, InteractionTestMode::And);
        let skin = settings.contact_skin;

        // Terrain: one fixed body; the ground is one un-oriented polyline (two-sided, no ghost
        // collisions at vertices), obstacles are convex quads.
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());
        let terrain_collider = |b: ColliderBuilder| {
            b.friction(FRICTION * p.friction)
                .friction_combine_rule(rule)
                .restitution(0.0)
                .contact_skin(skin)
                .collision_groups(terrain_groups)
        };
        let vertices: Vec<Vector> =
            terrain.x.iter().zip(&terrain.y).map(|(&x, &y)| Vector::new(x as f32, y as f32)).collect();
        if settings.terrain_polyline {
            let c = terrain_collider(ColliderBuilder::polyline(vertices, None));
            world.colliders.insert_with_parent(c, ground, &mut world.bodies);
        } else {
            for w in vertices.windows(2) {
                let c = terrain_collider(ColliderBuilder::segment(w[0], w[1]));
                world.colliders.insert_with_parent(c, ground, &mut world.bodies);
            }
        }
        for quad in &terrain.obstacles {
            let pts: Vec<Vector> = quad.iter().map(|p| Vector::new(p[0] as f32, p[1] as f32)).collect();
            let c = terrain_collider(ColliderBuilder::convex_hull(&pts).expect("obstacle quads are convex"));
            world.colliders.insert_with_parent(c, ground, &mut world.bodies);
        }

        // Robot: poses by forward kinematics from the hull (spec §6.1).
        let robot_collider = |b: ColliderBuilder, density: f32, friction: f32| {
            b.density(density * p.density)
                .friction(friction)
                .friction_combine_rule(rule)
                .restitution(0.0)
                .contact_skin(skin)
                .collision_groups(robot_groups)
        };
        let body = |pose: BodyPose| {
            RigidBodyBuilder::dynamic().translation(Vector::new(pose.x, pose.y)).rotation(pose.angle).can_sleep(false)
        };
        let hull_pts: Vec<Vector> =
            HULL_POLY.iter().map(|p| Vector::new(p[0] / SCALE as f32, p[1] / SCALE as f32)).collect();
        let hull = world.bodies.insert(body(state.hull));
        let hull_shape = ColliderBuilder::convex_hull(&hull_pts).expect("hull polygon is valid");
        let hull_collider = world.colliders.insert_with_parent(
            robot_collider(hull_shape, HULL_DENSITY, HULL_FRICTION),
            hull,
            &mut world.bodies,
        );

        let hull_pos = [state.hull.x, state.hull.y];
        let hull_com_local = {
            let lc = world.bodies[hull].local_center_of_mass();
            [lc.x, lc.y]
        };
        let hull_com = add(hull_pos, rot(state.hull.angle, hull_com_local));
        world.bodies[hull].set_linvel(Vector::new(state.hull_linvel[0], state.hull_linvel[1]), true);
        world.bodies[hull].set_angvel(state.hull_angvel, true);

        let mut legs = Vec::with_capacity(4);
        let mut leg_colliders = Vec::with_capacity(4);
        let mut joints = Vec::with_capacity(4);
        let hip = add(hull_pos, rot(state.hull.angle, [0.0, LEG_DOWN]));
        let (leg_h, [thigh_w, shin_w]) = leg_geometry(&p);
        let v_hip = carry(state.hull_linvel, state.hull_angvel, sub(hip, hull_com));
        for side in 0..2 {
            let (jh, jk) = (2 * side, 2 * side + 1);
            let thigh_angle = state.hull.angle + JOINT_REF[jh] + state.joint_angles[jh];
            let thigh_c = add(hip, rot(thigh_angle, [0.0, -leg_h / 2.0]));
            let knee = add(hip, rot(thigh_angle, [0.0, -leg_h]));
            let shin_angle = thigh_angle + JOINT_REF[jk] + state.joint_angles[jk];
            let shin_c = add(knee, rot(shin_angle, [0.0, -leg_h / 2.0]));
            let w_thigh = state.hull_angvel + state.joint_speeds[jh];
            let w_shin = w_thigh + state.joint_speeds[jk];
            let v_thigh = carry(v_hip, w_thigh, sub(thigh_c, hip));
            let v_knee = carry(v_hip, w_thigh, sub(knee, hip));
            let v_shin = carry(v_knee, w_shin, sub(shin_c, knee));

            let parts = [
                (thigh_c, thigh_angle, v_thigh, w_thigh, thigh_w / 2.0),
                (shin_c, shin_angle, v_shin, w_shin, shin_w / 2.0),
            ];
            for (c, angle, v, w, half_w) in parts {
                let h = world
                    .bodies
                    .insert(body(BodyPose { x: c[0], y: c[1], angle }).linvel(Vector::new(v[0], v[1])).angvel(w));
                let col = robot_collider(ColliderBuilder::cuboid(half_w, leg_h / 2.0), LEG_DENSITY, LEG_FRICTION);
                leg_colliders.push(world.colliders.insert_with_parent(col, h, &mut world.bodies));
                legs.push(h);
            }
            let (thigh, shin) = (legs[jh], legs[jk]);
            joints.push(world.impulse_joints.insert(
                hull,
                thigh,
                revolute(settings, &p, jh, [0.0, LEG_DOWN], leg_h),
                true,
            ));
            let knee_anchor = [0.0, -leg_h / 2.0];
            joints.push(world.impulse_joints.insert(thigh, shin, revolute(settings, &p, jk, knee_anchor, leg_h), true));
        }

        let robot = Robot {
            hull,
            legs: legs.try_into().expect("four legs"),
            joints: joints.try_into().expect("four joints"),
            hull_collider,
            leg_colliders: leg_colliders.try_into().expect("four leg colliders"),
        };
        Self { world, robot, settings: settings.clone(), perturbation: p }
    }

    /// Sets the four motors from an action (spec §6.2): the sign picks the target speed, |a|
    /// clipped to 1 scales the torque cap.
    pub fn set_motors(&mut self, action: &[f32; 4]) {
        for (j, &a) in action.iter().enumerate() {
            let speed = if j % 2 == 0 { SPEED_HIP } else { SPEED_KNEE };
            let target = if a > 0.0 {
                speed
            } else if a < 0.0 {
                -speed
            } else {
                0.0
            };
            let joint = self.world.impulse_joints.get_mut(self.robot.joints[j], true).expect("joint exists");
            joint.data.set_motor_velocity(JointAxis::AngX, target, self.settings.motor_factor);
            let cap = MOTORS_TORQUE * self.perturbation.torque;
            joint.data.set_motor_max_force(JointAxis::AngX, cap * a.abs().min(1.0));
        }
    }

    pub fn perturbation(&self) -> Perturbation {
        self.perturbation
    }

    /// Leg `k`'s (thigh, shin, thigh, shin) half width and half length, as built.
    pub fn leg_half_extents(&self, k: usize) -> [f32; 2] {
        let (leg_h, widths) = leg_geometry(&self.perturbation);
        [widths[k % 2] / 2.0, leg_h / 2.0]
    }

    pub fn step(&mut self) {
        self.world.step();
    }

    /// Changes the hull's velocity by [Δvx, Δvy, Δω] (m/s, m/s, rad/s), as a blow would.
    pub fn kick_hull(&mut self, [dvx, dvy, dw]: [f32; 3]) {
        let hull = &mut self.world.bodies[self.robot.hull];
        let v = hull.linvel();
        hull.set_linvel(Vector::new(v.x + dvx, v.y + dvy), true);
        let w = hull.angvel();
        hull.set_angvel(w + dw, true);
    }

    /// Box2D joint angle (child − parent − reference) and speed of joint `j`.
    pub fn joint(&self, j: usize) -> (f32, f32) {
        let (a, b) = if j % 2 == 0 {
            (self.robot.hull, self.robot.legs[j])
        } else {
            (self.robot.legs[j - 1], self.robot.legs[j])
        };
        let (ba, bb) = (&self.world.bodies[a], &self.world.bodies[b]);
        let angle = ba.rotation().angle_between(bb.rotation()) - JOINT_REF[j];
        (angle, bb.angvel() - ba.angvel())
    }

    /// Is any manifold point between this collider and the terrain within the touch distance?
    /// Contacts are those rapier computed at the start of the last step (pre-integration poses),
    /// which is also when Box2D's `Collide()` fires its callbacks.
    pub fn touching(&self, collider: ColliderHandle) -> bool {
        let limit = self.settings.touch_distance;
        self.world
            .narrow_phase
            .contact_pairs_with(collider)
            .any(|pair| pair.manifolds().iter().any(|m| m.points.iter().any(|p| p.dist <= limit)))
    }

    /// The terrain pieces near `collider`, each `(piece, touching)`: a piece is a polyline
    /// segment or an obstacle (collider index in the high bits, segment index in the low ones).
    /// For `contact_flags::ContactFlag`.
    pub fn terrain_contacts(&self, collider: ColliderHandle) -> Vec<(u64, bool)> {
        let limit = self.settings.touch_distance;
        let mut out = Vec::new();
        for pair in self.world.narrow_phase.contact_pairs_with(collider) {
            let ours_first = pair.collider1 == collider;
            let other = if ours_first { pair.collider2 } else { pair.collider1 };
            for m in pair.manifolds() {
                let segment = if ours_first { m.subshape2 } else { m.subshape1 };
                let piece = ((other.into_raw_parts().0 as u64) << 32) | segment as u64;
                out.push((piece, m.points.iter().any(|p| p.dist <= limit)));
            }
        }
        out
    }

    /// The five bodies (hull, then thigh and shin of leg −1, then of leg +1) as Box2D reports
    /// them: origin, angle, centre-of-mass velocity, angular velocity.
    pub fn body_states(&self) -> [BodyState; 5] {
        self.bodies().map(|h| {
            let b = &self.world.bodies[h];
            let (t, v) = (b.translation(), b.linvel());
            [t.x, t.y, b.rotation().angle(), v.x, v.y, b.angvel()]
        })
    }

    /// Teleports the five bodies to `states` (as [`WalkerWorld::body_states`] gives them). The
    /// contacts are found again at the next step; the solver's warm-start impulses stay.
    pub fn set_body_states(&mut self, states: &[BodyState; 5]) {
        for (h, s) in self.bodies().into_iter().zip(states) {
            let b = &mut self.world.bodies[h];
            b.set_position(Pose::new(Vector::new(s[0], s[1]), s[2]), false);
            b.set_linvel(Vector::new(s[3], s[4]), false);
            b.set_angvel(s[5], false);
        }
    }

    fn bodies(&self) -> [RigidBodyHandle; 5] {
        let l = self.robot.legs;
        [self.robot.hull, l[0], l[1], l[2], l[3]]
    }

    pub fn body_pose(&self, h: RigidBodyHandle) -> BodyPose {
        let b = &self.world.bodies[h];
        let t = b.translation();
        BodyPose { x: t.x, y: t.y, angle: b.rotation().angle() }
    }
}

/// The legs' length and the thigh's and shin's widths, with the perturbation's factors.
fn leg_geometry(p: &Perturbation) -> (f32, [f32; 2]) {
    (LEG_H * p.leg_length, [LEG_W * p.leg_width, SHIN_W * p.leg_width])
}

/// How much higher the hull starts with legs `leg_length` times the nominal, so that the lower
/// foot starts at the nominal height: the drop from hip to foot is linear in the legs' length.
fn spawn_lift(state: &RobotState, leg_length: f32) -> f32 {
    let drop = |side: usize| {
        let thigh = state.hull.angle + JOINT_REF[2 * side] + state.joint_angles[2 * side];
        let shin = thigh + JOINT_REF[2 * side + 1] + state.joint_angles[2 * side + 1];
        LEG_H * (thigh.cos() + shin.cos())
    };
    (leg_length - 1.0) * drop(0).max(drop(1))
}

fn revolute(settings: &PhysicsSettings, p: &Perturbation, j: usize, anchor1: [f32; 2], leg_h: f32) -> RevoluteJoint {
    // Identity joint frames: rapier's angle is θ_child − θ_parent, so the limits are shifted by
    // the Box2D reference angle, and widened by Box2D's slop.
    let [lo, hi] = joint_limits(j);
    let (r, slop) = (JOINT_REF[j], p.limit_slop.unwrap_or(settings.limit_slop));
    RevoluteJointBuilder::new()
        .local_anchor1(Vector::new(anchor1[0], anchor1[1]))
        .local_anchor2(Vector::new(0.0, leg_h / 2.0))
        .limits([lo + r - slop, hi + r + slop])
        .motor_model(MotorModel::AccelerationBased)
        .motor_velocity(0.0, settings.motor_factor)
        .motor_max_force(0.0)
        .contacts_enabled(false)
        .build()
}
