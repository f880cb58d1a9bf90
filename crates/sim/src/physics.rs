use rapier2d::prelude::*;
use robosoc_geom::{
    BallState, FieldGeometry, Pose, RobotId, RobotState, Side, Vec2, WheelSpeeds, WorldState,
    FRAME_DT,
};
use serde::{Deserialize, Serialize};

use crate::error::{invalid, Error};

/// Standard gravity (m/s²), for wheel normal forces.
const GRAVITY: f64 = 9.81;

/// Physical parameters of one bi-wheeled robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotParams {
    /// Side of the cube-shaped body (m); MiroSot / VSSS robots fit a 7.5 cm cube.
    pub size: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Wheel radius (m); commands are rim speeds, so this only converts to wheel rad/s.
    pub wheel_radius: f64,
    /// Distance between the wheel contact points (m).
    pub wheel_base: f64,
    /// First-order motor time constant (s).
    pub motor_time_constant: f64,
    /// Largest rim speed a motor reaches (m/s); commands beyond it saturate.
    pub max_rim_speed: f64,
    /// Tyre-floor friction coefficient for driving and braking (traction limit).
    pub traction_mu: f64,
    /// Tyre-floor friction coefficient across the wheels (lateral no-slip holds below it).
    pub lateral_mu: f64,
    /// Restitution of the body in collisions.
    pub restitution: f64,
    /// Friction of the body against walls, robots and the ball.
    pub friction: f64,
    /// A torque-limited motor that ramps each wheel's rim speed at a fixed rate instead of the
    /// first-order lag (FIRASim's robots; `None` keeps the first-order motor).
    pub ramp: Option<RampMotor>,
    /// Effective wheel track when turning on the spot (m); FIRASim's robots pivot as if their
    /// wheels were further apart when the two wheels turn opposite ways. `None`: `wheel_base`.
    pub spin_track: Option<f64>,
    /// Steps a command waits before the motors see it (the plant's own dead time, on top of
    /// any radio latency; FIRASim applies a command one step after the step it arrives in).
    pub command_delay_steps: u32,
}

/// The rate-limited motor model fitted to FIRASim: each wheel's rim speed moves towards its
/// command at a constant rate that depends on what the other wheel is asked to do, because
/// the chassis resists a common push far more than a twist.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RampMotor {
    /// Rim acceleration while both wheels speed up the same way (m/s²).
    pub paired: f64,
    /// Rim acceleration of a wheel whose partner holds its speed (m/s²).
    pub single: f64,
    /// Rim acceleration while the wheels are asked to change in opposite directions (m/s²).
    pub opposed: f64,
    /// Rim deceleration while a wheel slows towards rest or reverses (m/s²).
    pub brake: f64,
}

impl RampMotor {
    /// The largest change of one wheel's rim speed in `dt`, given the change it is asked for
    /// (`own`), its partner's (`other`) and its current rim speed.
    pub fn rate(&self, own: f64, other: f64, current: f64) -> f64 {
        // A change below a micrometre per second counts as holding.
        const HOLD: f64 = 1e-6;
        if own * current < 0.0 {
            self.brake
                .max(if own * other < 0.0 { self.opposed } else { 0.0 })
        } else if own * other < 0.0 && other.abs() > HOLD {
            self.opposed
        } else if other.abs() <= HOLD {
            self.single
        } else {
            self.paired
        }
    }
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            size: 0.075,
            mass: 0.5,
            wheel_radius: 0.02,
            wheel_base: 0.065,
            motor_time_constant: 0.040,
            max_rim_speed: 1.6,
            traction_mu: 0.8,
            lateral_mu: 1.0,
            restitution: 0.3,
            friction: 0.3,
            ramp: None,
            spin_track: None,
            command_delay_steps: 0,
        }
    }
}

impl RobotParams {
    /// Moment of inertia about the vertical axis: a solid cube, m s²/6 (spec `system.md` §2.6.4).
    pub fn inertia(&self) -> f64 {
        self.mass * self.size * self.size / 6.0
    }
}

/// Physical parameters of the ball.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BallParams {
    /// Radius (m): a golf ball, 42.7 mm across.
    pub radius: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Constant rolling deceleration (m/s²).
    pub rolling_deceleration: f64,
    /// Coefficient of restitution against the walls.
    pub wall_restitution: f64,
    /// Friction of the ball against walls and robots.
    pub wall_friction: f64,
    /// Share of a velocity given by placement that survives the first step, when a ball put
    /// down sliding without spin starts to roll (5/7 for a solid sphere; 1 keeps it all).
    pub placed_retention: f64,
    /// Below this speed the ball stops (m/s); FIRASim zeroes it under 0.01 m/s.
    pub stop_speed: f64,
}

impl Default for BallParams {
    fn default() -> Self {
        BallParams {
            radius: 0.0427 / 2.0,
            mass: 0.046,
            rolling_deceleration: 0.3,
            wall_restitution: 0.7,
            wall_friction: 0.1,
            placed_retention: 1.0,
            stop_speed: 0.0,
        }
    }
}

/// Everything the physics needs besides the field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsParams {
    /// Physics sub-steps per 60 Hz control frame.
    pub substeps: u32,
    /// Robot parameters (every robot is the same).
    pub robot: RobotParams,
    /// Ball parameters.
    pub ball: BallParams,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        PhysicsParams {
            substeps: 4,
            robot: RobotParams::default(),
            ball: BallParams::default(),
        }
    }
}

impl PhysicsParams {
    /// Rejects parameters the model cannot run with; the error names the parameter.
    pub fn validate(&self) -> Result<(), Error> {
        if self.substeps == 0 || self.substeps > 100 {
            return Err(invalid(
                "physics.substeps",
                format!("must be 1..=100, got {}", self.substeps),
            ));
        }
        let r = &self.robot;
        let checks = [
            ("robot.size", r.size),
            ("robot.mass", r.mass),
            ("robot.wheel_radius", r.wheel_radius),
            ("robot.wheel_base", r.wheel_base),
            ("robot.max_rim_speed", r.max_rim_speed),
            ("robot.traction_mu", r.traction_mu),
            ("robot.lateral_mu", r.lateral_mu),
            ("ball.radius", self.ball.radius),
            ("ball.mass", self.ball.mass),
        ];
        for (name, v) in checks {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(
                    format!("physics.{name}"),
                    format!("must be positive, got {v}"),
                ));
            }
        }
        if !(r.motor_time_constant.is_finite() && r.motor_time_constant >= 0.0) {
            return Err(invalid("physics.robot.motor_time_constant", "must be >= 0"));
        }
        if !(0.0..=1.0).contains(&self.ball.wall_restitution) {
            return Err(invalid(
                "physics.ball.wall_restitution",
                "must be within 0..=1",
            ));
        }
        if self.ball.rolling_deceleration < 0.0 {
            return Err(invalid("physics.ball.rolling_deceleration", "must be >= 0"));
        }
        if !(0.0..=1.0).contains(&self.ball.placed_retention) {
            return Err(invalid(
                "physics.ball.placed_retention",
                "must be within 0..=1",
            ));
        }
        if !(self.ball.stop_speed.is_finite() && self.ball.stop_speed >= 0.0) {
            return Err(invalid("physics.ball.stop_speed", "must be >= 0"));
        }
        if !(self.ball.wall_friction.is_finite() && self.ball.wall_friction >= 0.0) {
            return Err(invalid("physics.ball.wall_friction", "must be >= 0"));
        }
        if let Some(t) = r.spin_track {
            if !(t.is_finite() && t > 0.0) {
                return Err(invalid("physics.robot.spin_track", "must be positive"));
            }
        }
        if r.command_delay_steps > 60 {
            return Err(invalid(
                "physics.robot.command_delay_steps",
                "must be 0..=60",
            ));
        }
        if let Some(m) = &r.ramp {
            for (name, v) in [
                ("paired", m.paired),
                ("single", m.single),
                ("opposed", m.opposed),
                ("brake", m.brake),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(invalid(
                        format!("physics.robot.ramp.{name}"),
                        format!("must be positive, got {v}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

struct RobotBody {
    id: RobotId,
    handle: RigidBodyHandle,
    command: WheelSpeeds,
    /// Actual rim speeds of the motors (m/s), the state of the motor model.
    rim: WheelSpeeds,
    /// Commands not yet seen by the motors (the plant's dead time), oldest first.
    delayed: std::collections::VecDeque<WheelSpeeds>,
}

/// The physical world, stepped once per 60 Hz frame.
pub struct Simulator {
    world: PhysicsWorld,
    field: FieldGeometry,
    params: PhysicsParams,
    robots: Vec<RobotBody>,
    ball: RigidBodyHandle,
    frame: u64,
    /// Seconds per [`Simulator::step`].
    step_dt: f64,
    /// The ball was just given a velocity without spin: the next step rolls it up.
    ball_unspun: bool,
    /// Each team's latest contact with the ball since it was last placed (home, away).
    touches: [Option<Touch>; 2],
}

/// A run of contact between one robot and the ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Touch {
    /// The robot.
    pub robot: RobotId,
    /// Step at which this run of contact began.
    pub first: u64,
    /// Latest step of the run.
    pub last: u64,
}

/// Gap (m) between the ball's surface and a robot's side that still counts as a touch: rapier
/// keeps colliding bodies a fraction of a millimetre apart.
const TOUCH_GAP: f64 = 0.002;

fn v2(v: Vec2) -> Vector {
    Vector::new(v.x as Real, v.y as Real)
}

fn from_v(v: Vector) -> Vec2 {
    Vec2::new(v.x as f64, v.y as f64)
}

impl Simulator {
    /// Builds the world with the given robots placed in a row on the centre line and the ball at
    /// the centre; use the placement API or the [`crate::Referee`] to set up a kick-off.
    pub fn new(field: FieldGeometry, params: PhysicsParams, robots: &[RobotId]) -> Self {
        Self::with_step(field, params, robots, FRAME_DT)
    }

    /// As [`Simulator::new`], stepping `step_dt` seconds per [`Simulator::step`] (FIRASim
    /// steps 16 ms; robosoc's match loop a 60 Hz frame). Non-positive values mean 60 Hz.
    pub fn with_step(
        field: FieldGeometry,
        params: PhysicsParams,
        robots: &[RobotId],
        step_dt: f64,
    ) -> Self {
        let step_dt = if step_dt.is_finite() && step_dt > 0.0 {
            step_dt
        } else {
            FRAME_DT
        };
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = (step_dt / params.substeps as f64) as Real;
        // Centimetre-sized bodies: scale rapier's internal tolerances down from metres.
        world.integration_parameters.length_unit = 0.1;

        Self::build_walls(&mut world, &field, &params);

        let rp = &params.robot;
        let mut bodies = Vec::with_capacity(robots.len());
        for (i, &id) in robots.iter().enumerate() {
            let x = -0.5 + i as f64 * 0.1;
            let body = RigidBodyBuilder::dynamic()
                .translation(Vector::new(x as Real, field.half_width() as Real * 0.9))
                .can_sleep(false)
                .build();
            let handle = world.bodies.insert(body);
            let h = (rp.size / 2.0) as Real;
            let collider = ColliderBuilder::cuboid(h, h)
                .mass(rp.mass as Real)
                .restitution(rp.restitution as Real)
                .restitution_combine_rule(CoefficientCombineRule::Min)
                .friction(rp.friction as Real)
                .build();
            world
                .colliders
                .insert_with_parent(collider, handle, &mut world.bodies);
            bodies.push(RobotBody {
                id,
                handle,
                command: WheelSpeeds::STOP,
                rim: WheelSpeeds::STOP,
                delayed: std::collections::VecDeque::new(),
            });
        }

        let bp = &params.ball;
        let ball_body = RigidBodyBuilder::dynamic()
            .ccd_enabled(true)
            .can_sleep(false)
            .build();
        let ball = world.bodies.insert(ball_body);
        let collider = ColliderBuilder::ball(bp.radius as Real)
            .mass(bp.mass as Real)
            .restitution(bp.wall_restitution as Real)
            .friction(bp.wall_friction as Real)
            .build();
        world
            .colliders
            .insert_with_parent(collider, ball, &mut world.bodies);

        Simulator {
            world,
            field,
            params,
            robots: bodies,
            ball,
            frame: 0,
            step_dt,
            ball_unspun: false,
            touches: [None; 2],
        }
    }

    /// One thick wall box behind every edge of the field outline, so nothing tunnels through.
    fn build_walls(world: &mut PhysicsWorld, field: &FieldGeometry, params: &PhysicsParams) {
        let outline = field.boundary();
        let t = field.wall_thickness;
        for i in 0..outline.len() {
            let a = outline[i];
            let b = outline[(i + 1) % outline.len()];
            let d = b - a;
            let len = d.norm();
            // The outline runs counter-clockwise, so the outside is on the right.
            let outward = Vec2::new(d.y, -d.x).normalized();
            let centre = (a + b) * 0.5 + outward * (t / 2.0);
            let wall = ColliderBuilder::cuboid((len / 2.0) as Real, (t / 2.0) as Real)
                .position(Pose2::new(v2(centre), d.angle() as Real))
                .restitution(params.ball.wall_restitution as Real)
                .friction(0.1)
                .build();
            world.colliders.insert(wall);
        }
    }

    /// The field this world was built on.
    pub fn field(&self) -> &FieldGeometry {
        &self.field
    }

    /// The physical parameters.
    pub fn params(&self) -> &PhysicsParams {
        &self.params
    }

    /// Frames stepped so far.
    pub fn frame(&self) -> u64 {
        self.frame
    }

    /// Simulated time (s), from the frame count so it never drifts.
    pub fn time(&self) -> f64 {
        self.frame as f64 * self.step_dt
    }

    /// Seconds per step.
    pub fn step_dt(&self) -> f64 {
        self.step_dt
    }

    /// The robots, in the order given to [`Simulator::new`].
    pub fn robot_ids(&self) -> Vec<RobotId> {
        self.robots.iter().map(|r| r.id).collect()
    }

    fn index(&self, id: RobotId) -> Option<usize> {
        self.robots.iter().position(|r| r.id == id)
    }

    /// Sets the wheel command a robot follows from the next step on (like the radio link, the
    /// last command holds until a new one arrives). Unknown ids are ignored and reported.
    pub fn set_command(&mut self, id: RobotId, command: WheelSpeeds) -> bool {
        match self.index(id) {
            Some(i) => {
                self.robots[i].command = command;
                true
            }
            None => false,
        }
    }

    /// The current actual rim speeds of a robot's motors.
    pub fn rim_speeds(&self, id: RobotId) -> Option<WheelSpeeds> {
        self.index(id).map(|i| self.robots[i].rim)
    }

    /// Teleports a robot, at rest, with its motors stopped and its command cleared.
    pub fn place_robot(&mut self, id: RobotId, pose: Pose) -> bool {
        let Some(i) = self.index(id) else {
            return false;
        };
        let r = &mut self.robots[i];
        r.command = WheelSpeeds::STOP;
        r.rim = WheelSpeeds::STOP;
        r.delayed.clear();
        let body = &mut self.world.bodies[r.handle];
        body.set_position(Pose2::new(v2(pose.position()), pose.theta as Real), true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(0.0, true);
        true
    }

    /// Teleports the ball with the given velocity (given without spin, as FIRASim does: with
    /// `placed_retention` below 1 the first step loses the share a rolling ball cannot keep).
    pub fn place_ball(&mut self, pos: Vec2, vel: Vec2) {
        self.ball_unspun = vel.norm_sq() > 0.0;
        let body = &mut self.world.bodies[self.ball];
        body.set_position(Pose2::new(v2(pos), 0.0), true);
        body.set_linvel(v2(vel), true);
        body.set_angvel(0.0, true);
        // A placed ball starts a new play: nobody has touched it yet.
        self.touches = [None; 2];
    }

    /// The robot that touched the ball last since it was placed, if any.
    pub fn last_touch(&self) -> Option<Touch> {
        match self.touches {
            [Some(h), Some(a)] => Some(
                if a.last > h.last || (a.last == h.last && a.first > h.first) {
                    a
                } else {
                    h
                },
            ),
            [h, a] => h.or(a),
        }
    }

    /// A team's latest touch of the ball since it was placed.
    pub fn team_touch(&self, side: Side) -> Option<Touch> {
        self.touches[crate::rules::idx(side)]
    }

    /// Records which robots touch the ball after a physics step: the ball's centre within
    /// radius + [`TOUCH_GAP`] of a robot's square body.
    fn record_touches(&mut self) {
        let ball = from_v(self.world.bodies[self.ball].translation());
        let reach = self.params.ball.radius + TOUCH_GAP;
        let half = self.params.robot.size / 2.0;
        let frame = self.frame;
        for r in &self.robots {
            let b = &self.world.bodies[r.handle];
            let theta = b.rotation().angle() as f64;
            let d = ball - from_v(b.translation());
            let (c, s) = (theta.cos(), theta.sin());
            let local = Vec2::new(d.x * c + d.y * s, -d.x * s + d.y * c);
            let outside = Vec2::new(
                (local.x.abs() - half).max(0.0),
                (local.y.abs() - half).max(0.0),
            );
            if outside.norm() > reach {
                continue;
            }
            let slot = &mut self.touches[crate::rules::idx(r.id.side)];
            *slot = match *slot {
                Some(t) if t.robot == r.id && t.last + 1 >= frame => {
                    Some(Touch { last: frame, ..t })
                }
                _ => Some(Touch {
                    robot: r.id,
                    first: frame,
                    last: frame,
                }),
            };
        }
    }

    /// Sets a robot's velocity directly (for experiments; motors keep their state).
    pub fn set_robot_velocity(&mut self, id: RobotId, vel: Vec2, omega: f64) -> bool {
        let Some(i) = self.index(id) else {
            return false;
        };
        let body = &mut self.world.bodies[self.robots[i].handle];
        body.set_linvel(v2(vel), true);
        body.set_angvel(omega as Real, true);
        true
    }

    /// The exact state of one robot.
    pub fn robot_state(&self, id: RobotId) -> Option<RobotState> {
        self.index(id).map(|i| self.robot_state_at(i))
    }

    fn robot_state_at(&self, i: usize) -> RobotState {
        let r = &self.robots[i];
        let b = &self.world.bodies[r.handle];
        let t = b.translation();
        RobotState {
            id: r.id,
            pose: Pose::new(t.x as f64, t.y as f64, b.rotation().angle() as f64),
            vel: from_v(b.linvel()),
            omega: b.angvel() as f64,
        }
    }

    /// The exact state of the ball.
    pub fn ball_state(&self) -> BallState {
        let b = &self.world.bodies[self.ball];
        BallState {
            pos: from_v(b.translation()),
            vel: from_v(b.linvel()),
        }
    }

    /// The ground truth of the whole world.
    pub fn state(&self) -> WorldState {
        WorldState {
            frame: self.frame,
            time: self.time(),
            robots: (0..self.robots.len())
                .map(|i| self.robot_state_at(i))
                .collect(),
            ball: self.ball_state(),
        }
    }

    /// Total kinetic energy of robots and ball (J), for invariant checks.
    pub fn kinetic_energy(&self) -> f64 {
        let rp = &self.params.robot;
        let mut e = 0.0;
        for r in &self.robots {
            let b = &self.world.bodies[r.handle];
            e += 0.5 * rp.mass * from_v(b.linvel()).norm_sq()
                + 0.5 * rp.inertia() * (b.angvel() as f64).powi(2);
        }
        let b = &self.world.bodies[self.ball];
        e + 0.5 * self.params.ball.mass * from_v(b.linvel()).norm_sq()
    }

    /// Advances one 60 Hz frame: `substeps` × (wheel and ball forces, then a rapier step).
    pub fn step(&mut self) {
        let dt = self.step_dt / self.params.substeps as f64;
        let delay = self.params.robot.command_delay_steps as usize;
        for r in &mut self.robots {
            if delay > 0 {
                r.delayed.push_back(r.command);
                while r.delayed.len() > delay + 1 {
                    r.delayed.pop_front();
                }
            }
        }
        if self.ball_unspun {
            self.ball_unspun = false;
            let keep = self.params.ball.placed_retention;
            if keep < 1.0 {
                let body = &mut self.world.bodies[self.ball];
                let v = body.linvel();
                body.set_linvel(v * keep as Real, true);
            }
        }
        for _ in 0..self.params.substeps {
            self.apply_wheels(dt);
            self.apply_rolling(dt);
            self.world.step();
            self.record_touches();
        }
        self.frame += 1;
    }

    /// The differential-drive wheel model, as velocity-level impulses each sub-step.
    ///
    /// The motors follow their commands with a first-order lag and saturate at the top rim
    /// speed. The tyres then try to make the body move as the rims do: the forward and turning
    /// impulses that would do it exactly are split between the two wheels and each is clipped to
    /// its friction cone, μ·N·dt with N = m g / 2, so hard acceleration, braking and pushing
    /// matches slip instead of producing arbitrary forces. Sideways the wheels cancel lateral
    /// velocity up to μ_lat·m·g·dt (no lateral slip unless something shoves the robot harder).
    fn apply_wheels(&mut self, dt: f64) {
        let rp = &self.params.robot;
        let alpha = if rp.motor_time_constant > 0.0 {
            1.0 - (-dt / rp.motor_time_constant).exp()
        } else {
            1.0
        };
        let inertia = rp.inertia();
        let wheel_limit = rp.traction_mu * rp.mass * GRAVITY / 2.0 * dt;
        let lateral_limit = rp.lateral_mu * rp.mass * GRAVITY * dt;
        let half_base = rp.wheel_base / 2.0;
        let delay = rp.command_delay_steps as usize;
        for r in &mut self.robots {
            let command = if delay > 0 {
                // The queue holds delay + 1 commands once full; the oldest is the one due.
                if r.delayed.len() > delay {
                    r.delayed[0]
                } else {
                    WheelSpeeds::STOP
                }
            } else {
                r.command
            };
            let target = command.saturated(rp.max_rim_speed);
            let target =
                WheelSpeeds::new(finite_or_zero(target.left), finite_or_zero(target.right));
            match &rp.ramp {
                None => {
                    r.rim.left += (target.left - r.rim.left) * alpha;
                    r.rim.right += (target.right - r.rim.right) * alpha;
                }
                Some(m) => {
                    let (dl, dr) = (target.left - r.rim.left, target.right - r.rim.right);
                    let step_l = m.rate(dl, dr, r.rim.left) * dt;
                    let step_r = m.rate(dr, dl, r.rim.right) * dt;
                    r.rim.left += dl.clamp(-step_l, step_l);
                    r.rim.right += dr.clamp(-step_r, step_r);
                }
            }

            let body = &mut self.world.bodies[r.handle];
            let theta = body.rotation().angle() as f64;
            let fwd = Vec2::from_angle(theta);
            let lat = Vec2::new(-fwd.y, fwd.x);
            let v = from_v(body.linvel());
            let omega = body.angvel() as f64;
            let (v_f, v_l) = (v.dot(fwd), v.dot(lat));

            let v_target = (r.rim.left + r.rim.right) / 2.0;
            let w_target = (r.rim.right - r.rim.left) / track(rp, r.rim);
            let j_fwd = rp.mass * (v_target - v_f);
            let j_rot = inertia * (w_target - omega) / half_base;
            let right = (j_fwd / 2.0 + j_rot / 2.0).clamp(-wheel_limit, wheel_limit);
            let left = (j_fwd / 2.0 - j_rot / 2.0).clamp(-wheel_limit, wheel_limit);
            let j_lat = (-rp.mass * v_l).clamp(-lateral_limit, lateral_limit);

            let impulse = fwd * (left + right) + lat * j_lat;
            body.apply_impulse(v2(impulse), true);
            body.apply_torque_impulse(((right - left) * half_base) as Real, true);
        }
    }

    /// Constant rolling deceleration of the ball, stopping exactly at rest.
    fn apply_rolling(&mut self, dt: f64) {
        let decel = self.params.ball.rolling_deceleration;
        let body = &mut self.world.bodies[self.ball];
        let v = from_v(body.linvel());
        let speed = v.norm();
        if speed > 0.0 {
            let mut new_speed = (speed - decel * dt).max(0.0);
            if new_speed < self.params.ball.stop_speed {
                new_speed = 0.0;
            }
            body.set_linvel(v2(v * (new_speed / speed)), true);
        }
        // The ball is a point contact on the floor: it does not keep spin from collisions.
        body.set_angvel(0.0, true);
    }
}

/// The wheel track the rim speeds act through: `wheel_base` in straight runs and arcs, blending
/// towards `spin_track` as the motion becomes a turn on the spot.
fn track(rp: &RobotParams, rim: WheelSpeeds) -> f64 {
    match rp.spin_track {
        None => rp.wheel_base,
        Some(spin) => {
            let common = (rim.left + rim.right).abs() / 2.0;
            let diff = (rim.right - rim.left).abs() / 2.0;
            if common + diff == 0.0 {
                return rp.wheel_base;
            }
            let f = diff / (common + diff);
            rp.wheel_base + (spin - rp.wheel_base) * f * f
        }
    }
}

fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}
