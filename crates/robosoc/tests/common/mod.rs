//! Helpers shared by the integration tests.

#![allow(dead_code)] // each test binary uses its own subset

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// Runs the robosoc binary: (exit code, stdout, stderr).
pub fn robosoc(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_robosoc"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The shared data folder: $ROBOSOC_SHARED, or ../shared beside the checkout.
pub fn shared() -> PathBuf {
    match std::env::var_os("ROBOSOC_SHARED") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    }
}

/// A running server, killed when dropped.
pub struct Server {
    pub child: Child,
    pub addr: String,
    /// Lines the server wrote to stderr before it said where it listens.
    pub lines: Vec<String>,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn start(args: &[&str]) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_robosoc"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut seen = Vec::new();
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            seen.push(line.clone());
            if line.starts_with("spectators:") || line.starts_with("serving http://") {
                let _ = tx.send(seen.clone());
            }
        }
    });
    let mut lines = Vec::new();
    let mut addr = String::new();
    // A log server says "serving"; a live match also prints its controller line after it.
    let live = args.contains(&"--serve") || args.contains(&"--live");
    while let Ok(seen) = rx.recv_timeout(Duration::from_secs(60)) {
        lines = seen;
        if let Some(l) = lines.iter().find_map(|l| l.strip_prefix("serving http://")) {
            addr = l.split('/').next().unwrap_or("").to_string();
        }
        if !addr.is_empty() && (!live || lines.iter().any(|l| l.starts_with("spectators:"))) {
            break;
        }
    }
    assert!(
        !addr.is_empty(),
        "the server says where it listens: {lines:?}"
    );
    Server { child, addr, lines }
}
