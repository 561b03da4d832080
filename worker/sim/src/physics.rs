//! The rapier3d world of one robot on a plane. The only module that knows rapier.
//!
//! A robot becomes one rigid body per *segment*: the modules between hinges. Bricks and the
//! hinge halves on a segment are extra colliders of that body (cheaper and stiffer than fixed
//! joints, RAPIER.md §1.6). Each hinge is a revolute joint between its two segments, either a
//! multibody link (reduced coordinates, the default) or an impulse joint, as the sim profile
//! says. The servo is a velocity motor (MODEL.md §3) with the torque limit as its force cap.

use protocol::layout::{Layout, Mat3, Vec3};
use protocol::profile::{JointModel, SimProfile};
use protocol::{Body, Geometry, ModuleKind};
use rapier3d::glamx::{Mat3 as GMat3, Quat, Vec3 as GVec3};
use rapier3d::na::Unit;
use rapier3d::prelude::*;

/// The ground's collision group, and the robot's.
const GROUND: Group = Group::GROUP_1;
const ROBOT: Group = Group::GROUP_2;

/// How a hinge is reached in the world.
// A robot has at most 48 hinges, built once; boxing the joint would add an indirection to every
// step's read of it.
#[allow(clippy::large_enum_variant)]
enum Hinge {
    Multibody(MultibodyJointHandle),
    Impulse {
        handle: ImpulseJointHandle,
        parent: RigidBodyHandle,
        child: RigidBodyHandle,
        joint: RevoluteJoint,
    },
}

/// The core's state, in the world frame (f64 for the trajectory and fitness).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CorePose {
    /// The core's centre (m).
    pub position: [f64; 3],
    /// The direction the core's slot-0 face points, projected on the ground (rad, CCW from +x).
    pub heading: f64,
    /// The z component of the core's up axis: 1 when level, below 0 when upside down.
    pub up_z: f64,
}

/// What a box of the robot is, for drawing it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PartKind {
    Core,
    Brick,
    HingeFrame,
    HingeServo,
}

/// One box of the robot: which module it belongs to, what it is, and its half extents (m).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Part {
    pub module: usize,
    pub kind: PartKind,
    pub half_extents: [f64; 3],
}

/// A robot in a world with a ground plane, ready to step.
pub struct RobotWorld {
    world: PhysicsWorld,
    core: RigidBodyHandle,
    segments: Vec<RigidBodyHandle>,
    hinges: Vec<Hinge>,
    velocity_stiffness: f32,
    parts: Vec<(ColliderHandle, Part)>,
}

/// The robot's boxes and how they group into rigid segments, found by walking the tree.
struct Boxes {
    /// Each segment's origin: the core's, then each hinge's joint anchor.
    segment_origin: Vec<Vec3>,
    /// (hinge module, parent segment, child segment).
    joints: Vec<(usize, usize, usize)>,
    /// (segment, centre, rotation, size, mass).
    boxes: Vec<(usize, Vec3, Mat3, Vec3, f64)>,
    /// Beside `boxes`: the module and part each one is.
    box_parts: Vec<(usize, PartKind)>,
}

impl Boxes {
    fn of(body: &Body, layout: &Layout, g: &Geometry) -> Boxes {
        let n = body.modules.len();
        let mut segment_of = vec![0usize; n]; // the segment holding the module (a hinge's attach side)
        let mut far_segment = vec![0usize; n]; // for a hinge, the segment on its other side
        let mut segment_origin: Vec<Vec3> = vec![[0.0; 3]];
        let mut joints: Vec<(usize, usize, usize)> = Vec::new(); // (hinge module, parent seg, child seg)
        let mut boxes: Vec<(usize, Vec3, Mat3, Vec3, f64)> = Vec::new();
        let mut box_parts: Vec<(usize, PartKind)> = Vec::new(); // beside `boxes`
        for (i, m) in body.modules.iter().enumerate() {
            let l = &layout.modules[i];
            let seg = match m.parent {
                None => 0,
                Some(q) if body.modules[q].kind == ModuleKind::ActiveHinge => far_segment[q],
                Some(q) => segment_of[q],
            };
            segment_of[i] = seg;
            match m.kind {
                ModuleKind::Core => {
                    boxes.push((seg, l.position, l.rotation, g.core_size, g.core_mass));
                    box_parts.push((i, PartKind::Core));
                }
                ModuleKind::FixedBrick => {
                    boxes.push((seg, l.position, l.rotation, g.brick_size, g.brick_mass));
                    box_parts.push((i, PartKind::Brick));
                }
                ModuleKind::ActiveHinge => {
                    let child = segment_origin.len();
                    segment_origin.push(l.joint.as_ref().expect("hinges have joints").anchor);
                    far_segment[i] = child;
                    joints.push((i, seg, child));
                    // The frame is on the slot-0 side: on the parent's segment when the hinge attaches by slot 0.
                    let (frame_seg, servo_seg) =
                        if m.slot == 0 { (seg, child) } else { (child, seg) };
                    let frame = layout.along_hinge(i, g.hinge_frame_center);
                    let servo = layout.along_hinge(i, g.hinge_servo_center);
                    boxes.push((
                        frame_seg,
                        frame,
                        l.rotation,
                        g.hinge_frame_size,
                        g.hinge_frame_mass,
                    ));
                    boxes.push((
                        servo_seg,
                        servo,
                        l.rotation,
                        g.hinge_servo_size,
                        g.hinge_servo_mass,
                    ));
                    box_parts.push((i, PartKind::HingeFrame));
                    box_parts.push((i, PartKind::HingeServo));
                }
            }
        }
        Boxes { segment_origin, joints, boxes, box_parts }
    }
}

/// Each box as a collider of its segment, with what it is.
fn insert_parts(
    world: &mut PhysicsWorld,
    b: &Boxes,
    segments: &[RigidBodyHandle],
    profile: &SimProfile,
) -> Vec<(ColliderHandle, Part)> {
    let p = &profile.physics;
    let robot_filter = if p.self_collisions { GROUND | ROBOT } else { GROUND };
    let robot_groups = InteractionGroups::new(ROBOT, robot_filter, InteractionTestMode::And);
    let (boxes, box_parts, segment_origin) = (&b.boxes, &b.box_parts, &b.segment_origin);
    let mut parts = Vec::with_capacity(boxes.len());
    for ((seg, centre, rotation, size, mass), &(module, kind)) in boxes.iter().zip(box_parts) {
        let o = segment_origin[*seg];
        let local = GVec3::new(
            (centre[0] - o[0]) as f32,
            (centre[1] - o[1]) as f32,
            (centre[2] - o[2]) as f32,
        );
        let collider = ColliderBuilder::cuboid(
            size[0] as f32 / 2.0,
            size[1] as f32 / 2.0,
            size[2] as f32 / 2.0,
        )
        .position(Pose::from_parts(local, quat(rotation)))
        .mass(*mass as f32)
        .friction(p.friction as f32)
        .collision_groups(robot_groups);
        let handle = world.insert_collider(collider, Some(segments[*seg]));
        parts.push((
            handle,
            Part { module, kind, half_extents: [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0] },
        ));
    }
    parts
}

/// Each hinge as a revolute joint between its parent and child segments, its servo a
/// velocity motor within the servo's range.
fn insert_hinges(
    world: &mut PhysicsWorld,
    b: &Boxes,
    segments: &[RigidBodyHandle],
    layout: &Layout,
    profile: &SimProfile,
) -> Vec<Hinge> {
    let p = &profile.physics;
    let (joints, segment_origin) = (&b.joints, &b.segment_origin);
    let range = profile.servo.range_deg.to_radians() as f32;
    joints
        .iter()
        .map(|&(i, parent, child)| {
            let joint = layout.modules[i].joint.as_ref().expect("hinges have joints");
            let axis = GVec3::new(joint.axis[0] as f32, joint.axis[1] as f32, joint.axis[2] as f32);
            let rel = |o: Vec3| {
                GVec3::new(
                    (joint.anchor[0] - o[0]) as f32,
                    (joint.anchor[1] - o[1]) as f32,
                    (joint.anchor[2] - o[2]) as f32,
                )
            };
            let revolute = RevoluteJointBuilder::new(axis)
                .local_anchor1(rel(segment_origin[parent]))
                .local_anchor2(rel(segment_origin[child]))
                .contacts_enabled(false)
                .limits([-range, range])
                .motor_model(MotorModel::ForceBased)
                .motor_velocity(0.0, profile.servo.velocity_stiffness as f32)
                .motor_max_force(profile.servo.max_torque as f32)
                .build();
            let (b1, b2) = (segments[parent], segments[child]);
            match p.joints {
                JointModel::Multibody => Hinge::Multibody(
                    world
                        .insert_multibody_joint(b1, b2, revolute)
                        .expect("segments form a tree, parents first"),
                ),
                JointModel::Impulse => Hinge::Impulse {
                    handle: world.insert_impulse_joint(b1, b2, revolute),
                    parent: b1,
                    child: b2,
                    joint: revolute,
                },
            }
        })
        .collect::<Vec<_>>()
}

/// The multibody's damping and armature: only hinges are damped.
fn damp_hinges(world: &mut PhysicsWorld, h: MultibodyJointHandle, profile: &SimProfile) {
    let p = &profile.physics;
    let (mb, _) = world.multibody_joints.get_mut(h).expect("just inserted");
    mb.set_self_contacts_enabled(p.self_collisions);
    // rapier damps every free angular DoF by 0.1 by default, the root's too, which would
    // resist the core tipping in world space (RAPIER.md §2.4). Only hinges are damped here.
    let hinge_dofs: Vec<usize> =
        mb.links().filter(|l| !l.is_root()).map(|l| l.assembly_id()).collect();
    let damping = mb.damping_mut();
    damping.fill(0.0);
    for &k in &hinge_dofs {
        damping[k] = p.hinge_damping as f32;
    }
    for &k in &hinge_dofs {
        mb.armature_mut()[k] = p.hinge_armature as f32;
    }
}

impl RobotWorld {
    /// Builds the world: the robot at rest in its layout pose, its lowest point just above the
    /// ground, every joint at angle 0 with its motor commanding speed 0. Bodies, colliders and
    /// joints are inserted in one fixed order (the ground, the segments, their boxes, the
    /// hinges): their handles, and so the simulation, depend on it.
    pub fn new(body: &Body, layout: &Layout, profile: &SimProfile) -> RobotWorld {
        let p = &profile.physics;
        let mut world = PhysicsWorld::new();
        world.gravity = GVec3::new(0.0, 0.0, -(p.gravity as f32));
        let ip = &mut world.integration_parameters;
        ip.dt = 1.0 / p.step_hz as f32;
        ip.num_solver_iterations = p.substeps as usize;
        ip.num_internal_pgs_iterations = p.solver_iterations as usize;
        ip.length_unit = p.length_unit as f32;

        let ground_groups = InteractionGroups::new(GROUND, ROBOT, InteractionTestMode::And);
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        world.insert_collider(
            ColliderBuilder::halfspace(Unit::new_unchecked(GVec3::Z))
                .friction(p.friction as f32)
                .collision_groups(ground_groups),
            Some(ground),
        );

        let boxes = Boxes::of(body, layout, &profile.geometry);
        // Rest on the ground: lift by the lowest box bottom, plus half a millimetre to fall.
        let lowest = boxes
            .boxes
            .iter()
            .map(|(_, c, r, s, _)| c[2] - (0..3).map(|k| r[2][k].abs() * s[k] / 2.0).sum::<f64>())
            .fold(f64::INFINITY, f64::min);
        let lift = -lowest + 0.0005;
        let segments: Vec<RigidBodyHandle> = boxes
            .segment_origin
            .iter()
            .map(|o| {
                let at = GVec3::new(o[0] as f32, o[1] as f32, (o[2] + lift) as f32);
                world.insert_body(RigidBodyBuilder::dynamic().translation(at).can_sleep(false))
            })
            .collect();
        let parts = insert_parts(&mut world, &boxes, &segments, profile);
        let hinges = insert_hinges(&mut world, &boxes, &segments, layout, profile);
        if let Some(Hinge::Multibody(h)) = hinges.first() {
            damp_hinges(&mut world, *h, profile);
        }
        let core = segments[0];
        RobotWorld {
            world,
            core,
            segments,
            hinges,
            velocity_stiffness: profile.servo.velocity_stiffness as f32,
            parts,
        }
    }

    /// The robot's boxes, in the order of [`RobotWorld::part_poses`].
    pub fn parts(&self) -> Vec<Part> {
        self.parts.iter().map(|(_, p)| p.clone()).collect()
    }

    /// Every box's world pose now: centre (m) and rotation quaternion (x, y, z, w).
    pub fn part_poses(&self) -> Vec<[f64; 7]> {
        self.parts
            .iter()
            .map(|(h, _)| {
                let pose = self.world.colliders[*h].position();
                let (t, r) = (pose.translation, pose.rotation);
                [t.x as f64, t.y as f64, t.z as f64, r.x as f64, r.y as f64, r.z as f64, r.w as f64]
            })
            .collect()
    }

    /// Advances the world by one step.
    pub fn step(&mut self) {
        self.world.step();
    }

    /// The number of hinges, in body hinge order.
    pub fn hinge_count(&self) -> usize {
        self.hinges.len()
    }

    /// Commands hinge `i`'s motor to turn at `speed` rad/s (within its torque limit).
    pub fn set_hinge_speed(&mut self, i: usize, speed: f64) {
        let k = self.velocity_stiffness;
        match &self.hinges[i] {
            Hinge::Multibody(h) => {
                let (mb, link) = self.world.multibody_joints.get_mut(*h).expect("hinge exists");
                mb.link_mut(link).expect("hinge link").joint.data.set_motor_velocity(
                    JointAxis::AngX,
                    speed as f32,
                    k,
                );
            }
            Hinge::Impulse { handle, .. } => {
                let j = self.world.impulse_joints.get_mut(*handle, true).expect("hinge exists");
                j.data.set_motor_velocity(JointAxis::AngX, speed as f32, k);
            }
        }
    }

    /// Hinge `i`'s angle (rad), positive right-handed about its axis.
    pub fn hinge_angle(&self, i: usize) -> f64 {
        match &self.hinges[i] {
            Hinge::Multibody(h) => {
                let (mb, link) = self.world.multibody_joints.get(*h).expect("hinge exists");
                mb.link(link).expect("hinge link").joint().coords()[3] as f64
            }
            Hinge::Impulse { parent, child, joint, .. } => joint
                .angle(self.world.bodies[*parent].rotation(), self.world.bodies[*child].rotation())
                as f64,
        }
    }

    /// The core's position, heading and tilt.
    pub fn core_pose(&self) -> CorePose {
        let rb = &self.world.bodies[self.core];
        let t = rb.translation();
        let r = rb.rotation();
        let front = *r * GVec3::NEG_Y; // slot 0 faces −y in the core's frame
        let up = *r * GVec3::Z;
        CorePose {
            position: [t.x as f64, t.y as f64, t.z as f64],
            // Pinned atan2, so headings do not depend on the platform's libm.
            heading: libm::atan2(front.y as f64, front.x as f64),
            up_z: up.z as f64,
        }
    }

    /// The height of the core's centre above the ground (m).
    pub fn core_height(&self) -> f64 {
        self.world.bodies[self.core].translation().z as f64
    }

    /// The fastest linear speed of any segment (m/s), NaN if any state is not finite.
    pub fn max_speed(&self) -> f64 {
        let mut fastest = 0.0f64;
        for &h in &self.segments {
            let rb = &self.world.bodies[h];
            let (v, t) = (rb.linvel(), rb.translation());
            if !(v.is_finite() && t.is_finite() && rb.rotation().is_finite()) {
                return f64::NAN;
            }
            fastest = fastest.max(v.length() as f64);
        }
        fastest
    }

    /// Whether rapier quarantined a body for non-finite state during the last step.
    pub fn quarantined(&self) -> bool {
        !self.world.quarantine().is_empty()
    }

    /// The largest distance between a joint's two anchors (m): how far joints drift apart.
    pub fn max_joint_gap(&self) -> f64 {
        let mut gap = 0.0f64;
        for hinge in &self.hinges {
            let (b1, b2, data) = match hinge {
                Hinge::Multibody(h) => {
                    let (mb, link) = self.world.multibody_joints.get(*h).expect("hinge exists");
                    let l = mb.link(link).expect("hinge link");
                    let parent =
                        mb.link(l.parent_id().expect("a hinge has a parent")).expect("parent link");
                    (parent.rigid_body_handle(), l.rigid_body_handle(), l.joint.data)
                }
                Hinge::Impulse { handle, parent, child, .. } => (
                    *parent,
                    *child,
                    self.world.impulse_joints.get(*handle).expect("hinge exists").data,
                ),
            };
            let a1 = self.world.bodies[b1].position() * data.local_frame1.translation;
            let a2 = self.world.bodies[b2].position() * data.local_frame2.translation;
            gap = gap.max((a1 - a2).length() as f64);
        }
        gap
    }
}

fn quat(r: &Mat3) -> Quat {
    let col = |j: usize| GVec3::new(r[0][j] as f32, r[1][j] as f32, r[2][j] as f32);
    Quat::from_mat3(&GMat3::from_cols(col(0), col(1), col(2)))
}
