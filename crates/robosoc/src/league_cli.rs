//! `robosoc play` and `robosoc sim serve`: the league loops of `robosoc_runtime::league` behind
//! their command-line options.

use clap::Args;
use robosoc_league::{fira, vssref};
use robosoc_runtime::league::{self, PlayOptions, ServeOptions};
use std::path::PathBuf;

use crate::failure::Failure;
use crate::report::print_report;

/// `robosoc play`
#[derive(Args)]
pub struct PlayArgs {
    /// Play in FIRASim (or `robosoc sim serve --fira`): its Environment is our vision, our
    /// wheel commands go to its command port.
    #[arg(long)]
    pub fira: bool,
    /// Our team's colour.
    #[arg(long, default_value = "blue", value_parser = ["blue", "yellow"])]
    pub team: String,
    /// FIRASim's vision address (multicast group or unicast).
    #[arg(long, default_value = fira::DEFAULT_VISION_ADDR)]
    pub vision_addr: String,
    /// FIRASim's command address.
    #[arg(long, default_value = fira::DEFAULT_COMMAND_ADDR)]
    pub command_addr: String,
    /// Vision from a real SSL-Vision instead: `ssl-vision:ADDR` (e.g. ssl-vision:224.5.23.2:10006).
    #[arg(long)]
    pub vision: Option<String>,
    /// Wheel commands to real robots instead: `serial:PATH[@BAUD]` or `udp:HOST:PORT`.
    #[arg(long)]
    pub radio: Option<String>,
    /// Radio packet layout (start byte, speed bytes, full-scale m/s, checksum).
    #[arg(long, default_value = "start=0xAA,bytes=1,scale=1.5,checksum=xor")]
    pub radio_format: String,
    /// Radio batches per second.
    #[arg(long, default_value_t = 60.0)]
    pub radio_rate: f64,
    /// Interface address for multicast.
    #[arg(long, default_value = "127.0.0.1")]
    pub iface: String,
    /// Our strategy.
    #[arg(long, default_value = "stbc", value_parser = robosoc_play::STRATEGY_NAMES)]
    pub strategy: String,
    /// Motion controller (default: the configuration's).
    #[arg(long, value_parser = robosoc_motion::CONTROLLER_NAMES)]
    pub controller: Option<String>,
    /// Direction our team attacks: auto (blue +x, yellow -x, as FIRASim scores), +x or -x.
    #[arg(long, default_value = "auto")]
    pub attack: String,
    /// Robots in our team (default: the field preset's).
    #[arg(long)]
    pub robots: Option<usize>,
    /// Field preset until the simulator or SSL-Vision announces its geometry.
    #[arg(long, default_value = "vsss-3v3")]
    pub field: String,
    /// Robot profile: firasim (FIRASim's robots, the default), thesis, or a TOML file; sets
    /// the wheel radius and the controllers' limits.
    #[arg(long, default_value = "firasim", value_name = "NAME|FILE")]
    pub robot: String,
    /// Wheel radius (m) converting our rim speeds to FIRASim's wheel rad/s (default: the
    /// profile's; FIRASim's robots have 0.02 m).
    #[arg(long)]
    pub wheel_radius: Option<f64>,
    /// Follow a VSSReferee whose commands arrive here (224.5.23.2:10003 without a value).
    #[arg(long, num_args = 0..=1, default_missing_value = vssref::DEFAULT_COMMAND_ADDR)]
    pub vssref: Option<String>,
    /// Where our VSSRef_Placement answers go.
    #[arg(long, default_value = vssref::DEFAULT_PLACEMENT_ADDR)]
    pub placement_addr: String,
    /// Stop after this many seconds of the simulator's clock (FIRASim's `step`, in ms), counted
    /// from the first frame we see.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Exit when no vision arrives for this many seconds (after the first frame).
    #[arg(long)]
    pub quit_after_silence: Option<f64>,
    /// Link loss: stop every robot when no vision arrives for this long (ms), and again every
    /// 100 ms until it returns.
    #[arg(long, default_value_t = 250)]
    pub stop_after_ms: u64,
    /// Hysteresis on which field robot covers the upper half (cm, stbc): attacker and defender
    /// trade places only when clearly crossed (0: the thesis's plain y order).
    #[arg(long, default_value_t = 10.0)]
    pub role_hysteresis_cm: f64,
    /// Send the controllers' wheel speeds unchanged, even to a robot that pushes without
    /// moving (by default it backs off after 0.8 s within 2 cm: FIRASim's robots lock against
    /// walls and each other).
    #[arg(long)]
    pub no_stall_escape: bool,
    /// Match configuration TOML (tracking, motion and strategy parameters).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write our side of the match as a robosoc log (MCAP): detections, tracked world, every
    /// robot's command with its state path, the score; our team is the log's home team.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

impl PlayArgs {
    fn options(self) -> PlayOptions {
        PlayOptions {
            fira: self.fira,
            team: self.team,
            vision_addr: self.vision_addr,
            command_addr: self.command_addr,
            vision: self.vision,
            radio: self.radio,
            radio_format: self.radio_format,
            radio_rate: self.radio_rate,
            iface: self.iface,
            strategy: self.strategy,
            controller: self.controller,
            attack: self.attack,
            robots: self.robots,
            field: self.field,
            robot: self.robot,
            wheel_radius: self.wheel_radius,
            vssref: self.vssref,
            placement_addr: self.placement_addr,
            seconds: self.seconds,
            quit_after_silence: self.quit_after_silence,
            stop_after_ms: self.stop_after_ms,
            role_hysteresis_cm: self.role_hysteresis_cm,
            stall_escape: (!self.no_stall_escape).then(robosoc_motion::StallParams::default),
            config: self.config,
            log: self.log,
        }
    }
}

/// Runs `robosoc play`.
pub fn run_play(a: PlayArgs) -> Result<(), Failure> {
    let json = a.json;
    let sum = league::run_play(a.options())?;
    print_report(json, &sum, |s| {
        format!(
            "robosoc play ({}): {} frames, {} command batches, score {}-{}, {} resets, {} link losses, {} bad packets, {} placements\n",
            s.team,
            s.frames,
            s.commands_sent,
            s.goals_for,
            s.goals_against,
            s.resets,
            s.link_losses,
            s.bad_packets,
            s.placements_sent
        )
    })
}

/// `robosoc sim serve`
#[derive(Args)]
pub struct SimServeArgs {
    /// Speak FIRASim's protocol (publish Environment, accept Packet).
    #[arg(long)]
    pub fira: bool,
    /// Field preset.
    #[arg(long, default_value = "vsss-3v3")]
    pub field: String,
    /// Seed of the measurement noise (--noise-mm, --noise-deg), the kick-off ball offset
    /// (--kickoff-jitter-mm) and the built-in teams: the same seed gives the same match, bit
    /// for bit; another seed another match.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Gaussian noise on every published position (standard deviation, mm), like a real
    /// camera's; 0 publishes the exact state as FIRASim does.
    #[arg(long, default_value_t = 0.0)]
    pub noise_mm: f64,
    /// Gaussian noise on every published orientation (standard deviation, degrees).
    #[arg(long, default_value_t = 0.0)]
    pub noise_deg: f64,
    /// The ball is put down at a random offset up to this far from the centre spot at each
    /// kick-off (mm), so seeds give different matches (0: always on the spot, as FIRASim).
    #[arg(long, default_value_t = 10.0)]
    pub kickoff_jitter_mm: f64,
    /// Match length (s of simulated time).
    #[arg(long, default_value_t = 300.0)]
    pub duration: f64,
    /// Simulated milliseconds per step, one Environment each (FIRASim's 16 by default).
    #[arg(long, default_value_t = 16)]
    pub step_ms: u32,
    /// No referee, as FIRASim: robots start on its start line, nothing scores or restarts
    /// play (run `robosoc referee` beside it for a league match).
    #[arg(long)]
    pub no_referee: bool,
    /// Synchronous mode: advance one step once every outside team has sent a command packet
    /// (one step per packet with a single client), as reinforcement-learning users ask
    /// FIRASim for; without it the server steps at 60 Hz of the wall clock.
    #[arg(long)]
    pub sync: bool,
    /// Synchronous mode: step anyway when a team has sent nothing for this long (ms).
    #[arg(long, default_value_t = 2000)]
    pub sync_timeout_ms: u64,
    /// Unpaced: step as fast as possible without waiting for commands (needs no client).
    #[arg(long, conflicts_with = "sync")]
    pub fast: bool,
    /// Who plays blue (robosoc's home): external (a client over the protocol) or a built-in
    /// strategy playing on the exact state.
    #[arg(long, default_value = "external", value_parser = team_names())]
    pub blue: String,
    /// Who plays yellow (robosoc's away).
    #[arg(long, default_value = "external", value_parser = team_names())]
    pub yellow: String,
    /// Address the Environment is published to.
    #[arg(long, default_value = fira::DEFAULT_VISION_ADDR)]
    pub vision_addr: String,
    /// Address commands are received on.
    #[arg(long, default_value = fira::DEFAULT_COMMAND_ADDR)]
    pub command_addr: String,
    /// Interface address for multicast.
    #[arg(long, default_value = "127.0.0.1")]
    pub iface: String,
    /// Robot profile of the simulated robots and ball: firasim (fitted to FIRASim, the
    /// default), thesis, or a TOML file.
    #[arg(long, default_value = "firasim", value_name = "NAME|FILE")]
    pub robot: String,
    /// Wheel radius (m) converting FIRASim's wheel rad/s to our rim speeds (default: the
    /// profile's).
    #[arg(long)]
    pub wheel_radius: Option<f64>,
    /// Publish VSSRef commands for outside teams (224.5.23.2:10003 without a value) and take
    /// their placements.
    #[arg(long, num_args = 0..=1, default_missing_value = vssref::DEFAULT_COMMAND_ADDR)]
    pub vssref: Option<String>,
    /// Where teams' VSSRef_Placement arrive.
    #[arg(long, default_value = vssref::DEFAULT_PLACEMENT_ADDR)]
    pub placement_addr: String,
    /// Steps the game stays stopped after a VSSRef foul while placements arrive.
    #[arg(long, default_value_t = 30)]
    pub placement_steps: u32,
    /// Match configuration TOML (physics, referee, robots per team).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write the match log (MCAP) here: the exact state (as truth and as the tracked state
    /// the teams were sent), every robot's wheel command, the referee's events and the score,
    /// for `robosoc stats`, `plot` and `serve`.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

impl SimServeArgs {
    fn options(self) -> ServeOptions {
        ServeOptions {
            fira: self.fira,
            field: self.field,
            seed: self.seed,
            noise_mm: self.noise_mm,
            noise_deg: self.noise_deg,
            kickoff_jitter_mm: self.kickoff_jitter_mm,
            step_ms: self.step_ms,
            referee: !self.no_referee,
            duration: self.duration,
            sync: self.sync,
            sync_timeout_ms: self.sync_timeout_ms,
            fast: self.fast,
            blue: self.blue,
            yellow: self.yellow,
            vision_addr: self.vision_addr,
            command_addr: self.command_addr,
            iface: self.iface,
            robot: self.robot,
            wheel_radius: self.wheel_radius,
            vssref: self.vssref,
            placement_addr: self.placement_addr,
            placement_steps: self.placement_steps,
            config: self.config,
            log: self.log,
        }
    }
}

/// Runs `robosoc sim serve`.
pub fn run_sim_serve(a: SimServeArgs) -> Result<(), Failure> {
    let json = a.json;
    let sum = league::run_sim_serve(a.options())?;
    print_report(json, &sum, |s| {
        format!(
            "robosoc sim serve: {} steps ({:.1} s simulated, {:.1} s wall), blue {} – {} yellow, {} replacements ({} entries refused), {} bad packets\n",
            s.steps, s.duration_s, s.wall_s, s.goals_blue, s.goals_yellow, s.replacements, s.refused_replacements, s.bad_packets
        )
    })
}

/// Who can play a colour in `sim serve`: an outside client or any registered strategy.
fn team_names() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(
        std::iter::once("external").chain(robosoc_play::STRATEGY_NAMES),
    )
}

/// `robosoc sim calibrate`
#[derive(Args)]
pub struct SimCalibrateArgs {
    /// Folder of FIRASim recordings (`*.csv`, one experiment each; see shared/data/firasim).
    #[arg(long)]
    pub traces: PathBuf,
    /// Profile to start from and to replay with: a built-in name (thesis, firasim) or a TOML file.
    #[arg(long, default_value = "firasim")]
    pub robot: String,
    /// Replay with the profile as given, without fitting.
    #[arg(long)]
    pub no_fit: bool,
    /// Write the fitted profile here (TOML, readable by --robot).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Fits a robot profile to the recordings and reports the replay errors per experiment.
pub fn run_sim_calibrate(a: SimCalibrateArgs) -> Result<(), Failure> {
    let base = robosoc_runtime::config::robot_profile(&a.robot)?;
    let (profile, report) = robosoc_lab::calibrate::calibrate(&a.traces, &base, !a.no_fit)?;
    if let Some(out) = &a.out {
        std::fs::write(out, profile.to_toml())
            .map_err(|e| Failure::runtime(format!("cannot write {}: {e}", out.display())))?;
    }
    print_report(a.json, &report, |r| format!("{r}\n"))
}

/// `robosoc referee`
#[derive(Args)]
pub struct RefereeArgs {
    /// FIRASim's vision (Environment) address.
    #[arg(long, default_value = fira::DEFAULT_VISION_ADDR)]
    pub vision_addr: String,
    /// FIRASim's command address (our Replacement packets go there).
    #[arg(long, default_value = fira::DEFAULT_COMMAND_ADDR)]
    pub command_addr: String,
    /// Where VSSRef_Command is published.
    #[arg(long, default_value = vssref::DEFAULT_COMMAND_ADDR)]
    pub referee_addr: String,
    /// Where the teams' VSSRef_Placement arrive.
    #[arg(long, default_value = vssref::DEFAULT_PLACEMENT_ADDR)]
    pub placement_addr: String,
    /// Interface address for multicast.
    #[arg(long, default_value = "127.0.0.1")]
    pub iface: String,
    /// Field preset until the simulator announces its geometry.
    #[arg(long, default_value = "vsss-3v3")]
    pub field: String,
    /// Robot profile (robot size and ball radius of the placements).
    #[arg(long, default_value = "firasim", value_name = "NAME|FILE")]
    pub robot: String,
    /// Match configuration TOML (its [referee] section: rules = "vssref" | "thesis", times).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Length of a half (s of game time; the clock runs only in GAME_ON).
    #[arg(long, value_name = "SECS")]
    pub half: Option<f64>,
    /// Number of halves.
    #[arg(long)]
    pub halves: Option<u32>,
    /// Placement window after a foul (s; VSSReferee: 4), and the STOP that follows.
    #[arg(long, default_value_t = 4.0)]
    pub transition: f64,
    /// Placement window after a goal (s; VSSReferee: 8).
    #[arg(long, default_value_t = 8.0)]
    pub goal_transition: f64,
    /// The team that kicks off the first half (the other kicks off the second).
    #[arg(long, default_value = "blue", value_parser = ["blue", "yellow"])]
    pub first_kickoff: String,
    /// End the match when no Environment arrives for this long (s).
    #[arg(long, default_value_t = 5.0)]
    pub quit_after_silence: f64,
    /// Write the match as a robosoc log (MCAP): both teams, the events and the score, for
    /// `robosoc stats`, `plot` and `serve`.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `robosoc referee`.
pub fn run_referee(a: RefereeArgs) -> Result<(), Failure> {
    let json = a.json;
    let opts = league::RefereeOptions {
        vision_addr: a.vision_addr,
        command_addr: a.command_addr,
        referee_addr: a.referee_addr,
        placement_addr: a.placement_addr,
        iface: a.iface,
        field: a.field,
        robot: a.robot,
        config: a.config,
        half_duration: a.half,
        halves: a.halves,
        transition: a.transition,
        goal_transition: a.goal_transition,
        first_kickoff: a.first_kickoff,
        quit_after_silence: a.quit_after_silence,
        log: a.log,
    };
    let sum = league::run_referee(opts)?;
    print_report(json, &sum, |s| {
        format!(
            "robosoc referee: blue {} – {} yellow, {:.1} s of game time in {:.1} s simulated ({:.0} % in play), {} collisions, longest stuck ball {:.1} s{}\n",
            s.goals_blue,
            s.goals_yellow,
            s.game_time_s,
            s.sim_time_s,
            100.0 * s.game_on_share,
            s.collisions,
            s.longest_stuck_s,
            if s.full_time { ", full time" } else { ", cut short" }
        )
    })
}
