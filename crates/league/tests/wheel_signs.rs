//! FIRASim's wheel conventions, checked both ways against recordings of the real FIRASim
//! (`shared/data/firasim`, the exact commands sent and the state that followed): a command
//! packet as FIRASim received it decodes (`packet_wheels`) to rim speeds whose forward speed
//! and turn direction are what FIRASim did, and our rim speeds encode (`commands_packet`) to
//! the same wheel rad/s. Skips with a message where `../shared` is absent.

use robosoc_geom::WheelSpeeds;
use robosoc_league::ecosystem::fira_message::sim_to_ref::{Command, Commands, Packet};
use robosoc_league::fira::{commands_packet, packet_wheels, Colour, WHEEL_RADIUS};
use std::path::PathBuf;

struct Row {
    theta: f64,
    vx: f64,
    vy: f64,
    vtheta: f64,
    left: f64,
    right: f64,
}

fn trace(name: &str) -> Option<Vec<Row>> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/firasim");
    let path = dir.join(format!("{name}.csv"));
    let Ok(text) = std::fs::read_to_string(&path) else {
        eprintln!(
            "skipping: {} is absent (FIRASim recordings)",
            path.display()
        );
        return None;
    };
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (th, vx, vy, vt, wl, wr) = (
        col("theta"),
        col("vx"),
        col("vy"),
        col("vtheta"),
        col("wheel_left"),
        col("wheel_right"),
    );
    Some(
        lines
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                Row {
                    theta: v[th],
                    vx: v[vx],
                    vy: v[vy],
                    vtheta: v[vt],
                    left: v[wl],
                    right: v[wr],
                }
            })
            .collect(),
    )
}

/// The first command of the run and FIRASim's mean forward speed and turn rate over the last
/// 0.3 s of it (steady state).
fn steady(rows: &[Row]) -> ((f64, f64), f64, f64) {
    let first = rows
        .iter()
        .position(|r| r.left != 0.0 || r.right != 0.0)
        .unwrap();
    let cmd = (rows[first].left, rows[first].right);
    let last = first
        + rows[first..]
            .iter()
            .position(|r| (r.left, r.right) != cmd)
            .unwrap_or(rows.len() - first);
    // The state after a command shows its effect; average the final 0.3 s of the command.
    let window = &rows[(last - 19).max(first + 1)..=last.min(rows.len() - 1)];
    let n = window.len() as f64;
    let fwd = window
        .iter()
        .map(|r| r.vx * r.theta.cos() + r.vy * r.theta.sin())
        .sum::<f64>()
        / n;
    let turn = window.iter().map(|r| r.vtheta).sum::<f64>() / n;
    (cmd, fwd, turn)
}

#[test]
fn firasims_wheel_signs_and_radius_hold_both_ways() {
    for name in [
        "a_step_20",
        "a_step_rev30",
        "d_left_only_20_0",
        "d_right_only_0_20",
        "c_arc_40_20",
        "b_spin_m20_p20",
    ] {
        let Some(rows) = trace(name) else { return };
        let ((wl, wr), fwd, turn) = steady(&rows);
        // FIRASim → robosoc: the packet FIRASim got, decoded as our server decodes it.
        let p = Packet {
            cmd: Some(Commands {
                robot_commands: vec![Command {
                    id: 0,
                    yellowteam: false,
                    wheel_left: wl,
                    wheel_right: wr,
                }],
            }),
            replace: None,
        };
        let (_, w) = packet_wheels(&p, WHEEL_RADIUS)[0];
        let v = 0.5 * (w.left + w.right);
        // Forward speed: the sign always, the size within 3 % (0.020 m wheels) when straight.
        if v.abs() > 1e-9 {
            assert_eq!(v.signum(), fwd.signum(), "{name}: ours {v}, FIRASim {fwd}");
        }
        if wl == wr {
            assert!(
                (fwd - v).abs() <= 0.03 * v.abs(),
                "{name}: ours {v}, FIRASim {fwd}"
            );
        }
        // Turn direction: right wheel faster turns counter-clockwise (θ increasing).
        if wl != wr {
            assert_eq!(
                (w.right - w.left).signum(),
                turn.signum(),
                "{name}: ({wl}, {wr}) rad/s, FIRASim turned {turn} rad/s"
            );
        }
        // robosoc → FIRASim: our rim speeds become the same wheel rad/s.
        let back = commands_packet(
            Colour::Blue,
            &[(0, WheelSpeeds::new(w.left, w.right))],
            WHEEL_RADIUS,
        );
        let c = &back.cmd.unwrap().robot_commands[0];
        assert!((c.wheel_left - wl).abs() < 1e-9 && (c.wheel_right - wr).abs() < 1e-9);
    }
}
