//! Named robot profiles: everything about a robot and its ball that differs between the
//! thesis's MiroSot robots and the league simulator's — geometry, mass, motor model, wheel
//! radius (which converts FIRASim's wheel rad/s to rim speeds) and the ball's rolling and
//! bouncing — so the simulator, the league conversions and the controllers' limits agree.

use serde::{Deserialize, Serialize};

use crate::error::{invalid, Error};
use crate::physics::{BallParams, PhysicsParams, RampMotor, RobotParams};

/// A robot and ball model under a name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotProfile {
    /// The profile's name (`thesis`, `firasim`, or a file's own).
    pub name: String,
    /// Robot geometry, mass and motors.
    #[serde(default)]
    pub robot: RobotParams,
    /// The ball.
    #[serde(default)]
    pub ball: BallParams,
}

impl RobotProfile {
    /// Names of the built-in profiles.
    pub const PRESETS: [&'static str; 2] = ["thesis", "firasim"];

    /// The simulator's original robot: a 0.5 kg MiroSot cube with first-order motors (spec
    /// `system.md` §1.2, §2.6) and a golf ball.
    pub fn thesis() -> Self {
        RobotProfile {
            name: "thesis".into(),
            robot: RobotParams::default(),
            ball: BallParams::default(),
        }
    }

    /// FIRASim's robot (VSSSLeague/FIRASim, `config/Parsian.ini` and its code defaults) and
    /// ball, with the motor and ball figures fitted to the recordings in `shared/data/firasim`
    /// by `robosoc sim calibrate` (see BENCHMARKS.md for the replay errors).
    pub fn firasim() -> Self {
        RobotProfile {
            name: "firasim".into(),
            robot: RobotParams {
                size: 0.075,
                // BodyMass 2 (the ini's key is not read) + 2 wheels × 0.2 + 2 rollers × 0.001.
                mass: 2.402,
                wheel_radius: 0.020,
                wheel_base: 0.080,
                motor_time_constant: 0.0,
                max_rim_speed: 1.6,
                traction_mu: 1.2,
                lateral_mu: 1.0,
                restitution: 0.0,
                friction: 0.3,
                ramp: Some(RampMotor {
                    paired: 1.2572,
                    single: 1.4492,
                    opposed: 6.7022,
                    brake: 6.4807,
                }),
                spin_track: Some(0.085),
                command_delay_steps: 1,
            },
            ball: BallParams {
                radius: 0.0215,
                mass: 0.043,
                rolling_deceleration: 0.07565,
                wall_restitution: 0.2870,
                wall_friction: 0.375,
                placed_retention: 0.7122,
                stop_speed: 0.01,
            },
        }
    }

    /// The built-in profile called `name`.
    pub fn preset(name: &str) -> Result<Self, Error> {
        match name {
            "thesis" => Ok(Self::thesis()),
            "firasim" => Ok(Self::firasim()),
            o => Err(invalid(
                "robot",
                format!(
                    "'{o}' is neither a built-in profile ({}) nor a .toml file",
                    Self::PRESETS.join(", ")
                ),
            )),
        }
    }

    /// A profile from TOML (`name`, `[robot]`, `[ball]`; missing values take the thesis's).
    pub fn from_toml(text: &str) -> Result<Self, Error> {
        let p: RobotProfile =
            toml::from_str(text).map_err(|e| invalid("robot profile", e.to_string()))?;
        p.validate()?;
        Ok(p)
    }

    /// The profile as TOML, readable by [`RobotProfile::from_toml`].
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// Rejects values the simulator cannot run with.
    pub fn validate(&self) -> Result<(), Error> {
        self.physics(PhysicsParams::default().substeps).validate()
    }

    /// Physics parameters with this robot and ball.
    pub fn physics(&self, substeps: u32) -> PhysicsParams {
        PhysicsParams {
            substeps,
            robot: self.robot.clone(),
            ball: self.ball.clone(),
        }
    }

    /// Puts this robot and ball into `physics`, keeping its sub-steps.
    pub fn apply(&self, physics: &mut PhysicsParams) {
        physics.robot = self.robot.clone();
        physics.ball = self.ball.clone();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip_through_toml() {
        for name in RobotProfile::PRESETS {
            let p = RobotProfile::preset(name).unwrap();
            assert_eq!(RobotProfile::from_toml(&p.to_toml()).unwrap(), p);
        }
    }

    #[test]
    fn firasim_wheels_are_twenty_millimetres() {
        // Parsian.ini's WheelRadius 0.02: 50 rad/s on the wire is 1 m/s at the rim.
        assert_eq!(RobotProfile::firasim().robot.wheel_radius, 0.020);
    }

    #[test]
    fn unknown_profile_and_bad_values_are_errors() {
        assert!(RobotProfile::preset("nope")
            .unwrap_err()
            .to_string()
            .contains("thesis, firasim"));
        let e = RobotProfile::from_toml("name = \"x\"\n[robot]\nmass = -1.0").unwrap_err();
        assert!(e.to_string().contains("robot.mass"), "{e}");
        assert!(RobotProfile::from_toml("name = \"x\"\n[robot]\nbogus = 1").is_err());
    }

    #[test]
    fn thesis_profile_is_the_simulator_default() {
        let p = RobotProfile::thesis();
        assert_eq!(p.physics(4), PhysicsParams::default());
    }
}
