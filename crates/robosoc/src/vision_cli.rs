//! `robosoc vision …`: the vision stage's benchmarks and accuracy (Table 3.1), thresholds
//! calibration, detection on recordings and the two-camera vision node.

use clap::Subcommand;

use crate::match_cli::{build_config, SetupArgs};
use std::path::PathBuf;

use crate::failure::{runtime, usage, Failure};

#[derive(Subcommand)]
pub(crate) enum VisionCommand {
    /// The named field landmarks a landmarks file may use, where each is on the field, and the
    /// file's other keys — the first step of calibrating a real camera.
    #[command(after_help = "Example:\n  robosoc vision landmarks --field vsss-3v3 > lm.toml")]
    Landmarks {
        /// Field preset.
        #[arg(long, default_value = "vsss-3v3")]
        field: String,
    },
    /// A vision node of the distributed two-camera vision (thesis §3.8): processes one
    /// camera's half of the field (overlap band scanned fully, the rest tracked incrementally)
    /// and sends SSL-Vision detection frames with its camera id to the strategy server
    /// (`robosoc match --vision nodes`).
    #[command(
        after_help = "Example:\n  robosoc vision node --camera 0 --listen 127.0.0.1:10031 --server 127.0.0.1:10030"
    )]
    Node {
        /// Camera id: 0 (left half) or 1 (right half).
        #[arg(long)]
        camera: u32,
        /// This node's address (the server's feed and requests arrive here; default: the
        /// config's vision.nodes entry for this camera).
        #[arg(long)]
        listen: Option<String>,
        /// The strategy server's address (default: the config's vision.nodes.listen).
        #[arg(long)]
        server: Option<String>,
        /// Field preset (must match the server's).
        #[arg(long)]
        field: Option<String>,
        /// Camera resolution WxH (default: the config's camera).
        #[arg(long, value_parser = parse_resolution)]
        resolution: Option<(u32, u32)>,
        /// Configuration file (TOML), as the server's.
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
        /// Stop after this many frames (default: run until killed).
        #[arg(long, default_value_t = 0)]
        frames: u64,
        /// Exit when nothing arrives for this many seconds.
        #[arg(long)]
        quit_after_silence: Option<f64>,
        /// A real camera instead of the simulator's feed: a video, an image, a directory of
        /// images or a V4L2 device; detections go to --server (use the SSL-Vision group
        /// 224.5.23.2:10006 and `--vision ssl-vision:ADDR` on the strategy server).
        #[arg(long, value_name = "PATH", requires = "thresholds")]
        source: Option<PathBuf>,
        /// With --source: the colour thresholds (robosoc vision calibrate).
        #[arg(long, value_name = "FILE")]
        thresholds: Option<PathBuf>,
        /// With --source: landmarks for the field calibration (default: an overhead camera).
        #[arg(long, value_name = "FILE")]
        landmarks: Option<PathBuf>,
        /// With --source: frames at the source's rate (a live camera) instead of as fast as
        /// they decode.
        #[arg(long)]
        realtime: bool,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Table 3.1 reproduced: the four colour systems (and the run-length labeller) × 4, 7 and 11
    /// objects × incremental and full tracking, on rendered frames.
    #[command(after_help = "Example:\n  robosoc vision bench --frames 200 --resolution 320x240")]
    Bench {
        /// Frames per measurement (the thesis averages 1000).
        #[arg(long, default_value_t = 1000)]
        frames: usize,
        /// Image sizes, e.g. 320x240 (repeatable; default 320x240 and 640x480).
        #[arg(long, value_parser = parse_resolution)]
        resolution: Vec<(u32, u32)>,
        /// Also run the OpenCV peer (bench/opencv_vision.py) on the same 640x480 frames and print
        /// the time ratio.
        #[arg(long)]
        vs_opencv: bool,
        /// Python interpreter with opencv-python-headless and numpy.
        #[arg(long, default_value = "python3")]
        python: String,
        /// The OpenCV peer script.
        #[arg(long, default_value = "bench/opencv_vision.py")]
        opencv_script: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Sample a colour class from a rectangle of an image (or a video's frame) and write it to a
    /// thresholds file (created or updated).
    #[command(
        after_help = "Example:\n  robosoc vision calibrate frame.png --class ball --rect 55,318,10,10 --space yuv-prime --thresholds th.toml"
    )]
    Calibrate {
        /// Image (PNG/JPEG) or video (its first frame, or the one `--frame` / `--time` picks).
        image: PathBuf,
        /// Class name: ball, home, away, id0, id1, … or an id colour a pattern's id table names
        /// (red, green, cyan, magenta for `--pattern league-two-patch`).
        #[arg(long, required_unless_present = "landmarks")]
        class: Option<String>,
        /// Instead of sampling a colour: fit the landmarks file's calibration to this picture
        /// and print every landmark's residual, the RMS, the lens parameters and any warning.
        #[arg(long, conflicts_with_all = ["class", "rect", "remove", "pattern", "add"])]
        landmarks: Option<PathBuf>,
        /// With --landmarks: write the fitted lens as OpenCV's camera matrix and distortion
        /// coefficients (FileStorage .yml, or .json).
        #[arg(long, requires = "landmarks")]
        opencv_out: Option<PathBuf>,
        /// With --landmarks: draw the landmarks (given: green cross, fitted: red circle) and the
        /// field's lines through the fitted calibration into this PNG.
        #[arg(long, requires = "landmarks")]
        annotate: Option<PathBuf>,
        /// With --landmarks: print JSON.
        #[arg(long, requires = "landmarks")]
        json: bool,
        /// The pattern(s) robots wear, written to the file: thesis, league-two-patch,
        /// one-id-circle (repeat for a field with several; edit the file's [[patterns]] for
        /// other geometry). Absent: the file's patterns stay as they are.
        #[arg(long, value_parser = robosoc_vision::pattern::Preset::from_name, conflicts_with = "remove")]
        pattern: Vec<robosoc_vision::pattern::Preset>,
        /// Rectangle X,Y,W,H in pixels.
        #[arg(long, value_parser = robosoc_vision::files::parse_rect)]
        rect: Vec<[u32; 4]>,
        /// Sample this video frame (0 = the first).
        #[arg(long, conflicts_with = "time")]
        frame: Option<usize>,
        /// Sample the video frame at this time (s), at the video's frame rate.
        #[arg(long)]
        time: Option<f64>,
        /// Remove the class from the thresholds file (undo a bad sample) instead of sampling.
        #[arg(long, conflicts_with_all = ["rect", "add"])]
        remove: bool,
        /// Colour space of the thresholds.
        #[arg(long, value_enum, default_value = "yuv-prime")]
        space: SpaceArg,
        /// Widen each channel's range by this percentage of its span.
        #[arg(long, default_value_t = 15.0)]
        margin: f64,
        /// Widen the luminance range by this percentage of its full range (the thesis advises a
        /// wide Y span for changing light).
        #[arg(long, default_value_t = 10.0)]
        luma: f64,
        /// Extend the class's existing thresholds instead of replacing them.
        #[arg(long)]
        add: bool,
        /// Thresholds file to create or update.
        #[arg(long, default_value = "thresholds.toml")]
        thresholds: PathBuf,
    },
    /// Find blobs and objects in an image, a directory of images or a video; print them (pixel
    /// and field coordinates) and optionally draw them.
    #[command(
        after_help = "Example:\n  robosoc vision detect match.mp4 --thresholds th.toml --landmarks lm.toml --annotate out.mp4"
    )]
    Detect {
        /// Image, directory of images, or video.
        input: PathBuf,
        /// Thresholds file (from `robosoc vision calibrate`).
        #[arg(long)]
        thresholds: PathBuf,
        /// Landmarks file for image → field coordinates (default: the field fills the image).
        #[arg(long)]
        landmarks: Option<PathBuf>,
        /// Field preset, when no landmarks are given.
        #[arg(long, default_value = "vsss-3v3")]
        field: String,
        /// No field in the picture (a tag sheet, a bench test): the image is a flat plane at
        /// this many pixels per metre, centred, +x right and +y up.
        #[arg(long, conflicts_with = "landmarks")]
        scale: Option<f64>,
        /// Draw blobs and objects into this PNG (first frame) or video (.mp4).
        #[arg(long)]
        annotate: Option<PathBuf>,
        /// Stop after this many frames.
        #[arg(long)]
        frames: Option<usize>,
        /// Deliver frames at the source's frame rate through the four-buffer capture ring
        /// (frames processing cannot keep up with are dropped and counted).
        #[arg(long)]
        realtime: bool,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Write every frame's detections to this CSV file (the columns of a log's
        /// detections.csv).
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Adaptive thresholds under a slow lighting ramp with flicker: detection and error per
    /// interval, fixed thresholds against adaptive ones.
    #[command(after_help = "Example:\n  robosoc vision adaptive --frames 1800 --ramp -0.02")]
    Adaptive {
        /// Frames to evaluate.
        #[arg(long, default_value_t = 2400)]
        frames: usize,
        /// Relative brightness change per second.
        #[arg(long, default_value_t = -0.015, allow_negative_numbers = true)]
        ramp: f64,
        /// Number of reporting intervals.
        #[arg(long, default_value_t = 4)]
        intervals: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Position, heading and detection accuracy of camera vision against ground truth.
    #[command(after_help = "Example:\n  robosoc vision accuracy --frames 600 --json")]
    Accuracy {
        /// Frames per configuration.
        #[arg(long, default_value_t = 1200)]
        frames: usize,
        /// Image sizes (repeatable; default 320x240 and 640x480).
        #[arg(long, value_parser = parse_resolution)]
        resolution: Vec<(u32, u32)>,
        /// Sensor noise levels σ in grey levels (repeatable; default 0, 3, 6).
        #[arg(long)]
        noise: Vec<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum SpaceArg {
    /// YUV (eq 3.12 conversion; systems #1–#3).
    Yuv,
    /// Y'U'V' (eq 3.13; system #4).
    YuvPrime,
}

pub(crate) fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got '{s}'"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width in '{s}'"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height in '{s}'"))?;
    if !(16..=4096).contains(&w) || !(16..=4096).contains(&h) {
        return Err(format!("resolution {w}x{h} out of range (16..=4096)"));
    }
    Ok((w, h))
}

pub(crate) fn cmd_vision(v: VisionCommand) -> Result<(), Failure> {
    let default_res = vec![(320, 240), (640, 480)];
    match v {
        VisionCommand::Bench {
            frames,
            resolution,
            vs_opencv,
            python,
            opencv_script,
            json,
        } => {
            if frames == 0 {
                return Err(usage("--frames must be at least 1"));
            }
            if vs_opencv {
                let c = robosoc_lab::vision::vs_opencv(frames, (640, 480), &python, &opencv_script)
                    .map_err(runtime)?;
                if json {
                    println!(
                        "{}",
                        serde_json::to_string(&c).map_err(|e| runtime(e.to_string()))?
                    );
                } else {
                    print!("{}", c.markdown());
                }
                return Ok(());
            }
            let res = if resolution.is_empty() {
                default_res
            } else {
                resolution
            };
            let b = robosoc_lab::vision::bench(frames, &res).map_err(runtime)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&b).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                print!("{}", b.markdown());
            }
        }
        VisionCommand::Landmarks { field } => {
            use robosoc_vision::calibrate::{describe_landmark, landmarks};
            let g = robosoc_geom::FieldPreset::from_name(&field)
                .map_err(|e| usage(e.to_string()))?
                .geometry();
            println!("# A landmarks file for `vision detect --landmarks` and `vision node`.");
            println!(
                "# Give the pixel (column, row) of at least four landmarks you can see, spread"
            );
            println!(
                "# over the picture; more improve the fit. Field coordinates in metres: +x to"
            );
            println!("# the right end, +y to the top side, origin at the centre.");
            println!("field = \"{field}\"");
            println!(
                "# Height (m) of the camera's lens above the floor: patches 7.5 cm up and the"
            );
            println!("# ball's centre are mapped on their own planes, not the floor.");
            println!("camera_height = 2.0");
            println!(
                "# Lens terms to fit besides the homography: any of \"k1\", \"k2\", \"k3\", \"p1\","
            );
            println!(
                "# \"p2\", \"centre\" (OpenCV's model). Each term needs landmarks spread to the"
            );
            println!(
                "# picture's edges; check with `vision calibrate IMAGE --landmarks THIS_FILE`,"
            );
            println!(
                "# which prints every landmark's residual and warns when terms are not settled."
            );
            println!("distortion = []");
            println!(
                "# Or start from an OpenCV calibration (camera matrix + distortion coefficients):"
            );
            println!("# opencv = \"camera.yml\"");
            println!();
            for (name, p) in landmarks(&g) {
                println!(
                    "# {name:<22} ({:+.3}, {:+.3}) m  {}",
                    p.x,
                    p.y,
                    describe_landmark(&name)
                );
            }
            println!();
            println!(
                "[[points]]\nname = \"centre\"\npixel = [0.0, 0.0]   # replace with the pixel"
            );
        }
        VisionCommand::Calibrate {
            image,
            class,
            rect,
            frame,
            time,
            remove,
            pattern,
            landmarks,
            opencv_out,
            annotate,
            json,
            space,
            margin,
            luma,
            add,
            thresholds,
        } => {
            if let Some(lm) = landmarks {
                let img = read_frame(&image, frame, time)?;
                return crate::lens_cli::fit(
                    &img,
                    &lm,
                    opencv_out.as_deref(),
                    annotate.as_deref(),
                    json,
                );
            }
            let class = class.expect("clap requires --class without --landmarks");
            use robosoc_vision::files::{
                calibrate_class, overlapping_classes, two_colours, ThresholdsFile,
            };
            use robosoc_vision::lut::System;
            if remove {
                if !thresholds.exists() {
                    return Err(usage(format!("{} does not exist", thresholds.display())));
                }
                let mut file = ThresholdsFile::load(&thresholds)?;
                let before = file.classes.len();
                file.classes.retain(|c| c.name != class);
                if file.classes.len() == before {
                    return Err(usage(format!(
                        "{} has no class '{class}' (classes: {})",
                        thresholds.display(),
                        file.classes
                            .iter()
                            .map(|c| c.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )));
                }
                file.areas.remove(&class);
                file.save(&thresholds)?;
                println!("{class} removed from {}", thresholds.display());
                return Ok(());
            }
            if rect.is_empty() {
                return Err(usage("give at least one --rect X,Y,W,H"));
            }
            if !(0.0..=500.0).contains(&margin) || !(0.0..=100.0).contains(&luma) {
                return Err(usage("--margin must be 0..500 and --luma 0..100 (percent)"));
            }
            let system = match space {
                SpaceArg::Yuv => System::YuvShift,
                SpaceArg::YuvPrime => System::YuvPrime,
            };
            let img = read_frame(&image, frame, time)?;
            let mut file = if thresholds.exists() {
                ThresholdsFile::load(&thresholds)?
            } else {
                ThresholdsFile {
                    system,
                    min_area: 8,
                    heading_offset_deg: 0.0,
                    patch_separation: 0.035,
                    max_patch_separation: 0.06,
                    classes: vec![],
                    field_margin: None,
                    mask: None,
                    areas: Default::default(),
                    require_id: false,
                    patterns: vec![],
                    dir: Default::default(),
                }
            };
            if !pattern.is_empty() {
                file.patterns = pattern
                    .iter()
                    .map(|p| robosoc_vision::pattern::PatternSpec {
                        preset: Some(*p),
                        ..Default::default()
                    })
                    .collect();
            }
            if file.system.space() != system.space() {
                return Err(usage(format!(
                    "{} holds {:?} thresholds; calibrate with the same --space",
                    thresholds.display(),
                    file.system.space()
                )));
            }
            let mut c = None::<robosoc_vision::lut::ClassThresholds>;
            for r in &rect {
                if let Some((share, a, b)) = two_colours(&img, *r, system) {
                    eprintln!(
                        "warning: rectangle {},{},{},{} spans two colours ({:.0} % of its pixels \
                         near ({:.0}, {:.0}, {:.0}), the rest near ({:.0}, {:.0}, {:.0})): the \
                         class takes in both; sample inside one patch",
                        r[0],
                        r[1],
                        r[2],
                        r[3],
                        share * 100.0,
                        a[0],
                        a[1],
                        a[2],
                        b[0],
                        b[1],
                        b[2]
                    );
                }
                let t = calibrate_class(&img, *r, &class, system, margin / 100.0, luma / 100.0)
                    .map_err(usage)?;
                c = Some(match c {
                    None => t,
                    Some(mut a) => {
                        for k in 0..3 {
                            a.min[k] = a.min[k].min(t.min[k]);
                            a.max[k] = a.max[k].max(t.max[k]);
                        }
                        a
                    }
                });
            }
            let mut c = c.expect("at least one rect");
            if let Some(old) = file.classes.iter_mut().find(|x| x.name == class) {
                if add {
                    for k in 0..3 {
                        c.min[k] = c.min[k].min(old.min[k]);
                        c.max[k] = c.max[k].max(old.max[k]);
                    }
                }
                *old = c.clone();
            } else {
                file.classes.push(c.clone());
            }
            file.save(&thresholds)?;
            for (a, b) in overlapping_classes(&file.ordered()) {
                if a == class || b == class {
                    eprintln!(
                        "warning: the {a} and {b} boxes overlap: a colour in both counts as {a} \
                         only; narrow one (sample again without --add) or remove it with \
                         `--class {class} --remove`"
                    );
                }
            }
            println!(
                "{} {:?}: min {:?} max {:?} → {}",
                class,
                file.system.space(),
                c.min,
                c.max,
                thresholds.display()
            );
        }
        VisionCommand::Detect {
            input,
            thresholds,
            landmarks,
            field,
            scale,
            annotate,
            frames,
            realtime,
            json,
            csv,
        } => {
            use robosoc_runtime::detect::detect;
            use robosoc_vision::files::ThresholdsFile;
            let th = ThresholdsFile::load(&thresholds)?;
            use robosoc_runtime::detect::Mapping;
            let mapping = match (&landmarks, scale) {
                (Some(p), _) => Mapping::Landmarks(p),
                (None, Some(s)) => Mapping::Flat(s),
                (None, None) => Mapping::Field(&field),
            };
            let report = detect(&input, &th, mapping, annotate.as_deref(), frames, realtime)
                .map_err(runtime)?;
            if let Some(p) = &csv {
                robosoc_runtime::detect::write_csv(p, &report.detections, report.fps)
                    .map_err(runtime)?;
            }
            if report.duplicate_ids > 0 {
                eprintln!(
                    "warning: {} time(s) two robots of one team wore the same id; the better fit \
                     kept it and the other is reported without an id (are two id colours in \
                     one class? see `vision calibrate`'s overlap warnings)",
                    report.duplicate_ids
                );
            }
            if json {
                let v = serde_json::json!({
                    "frames": report.frames,
                    "duplicate_ids": report.duplicate_ids,
                    "objects": report.stats,
                    "ring": report.ring,
                    "detections": report.detections,
                });
                println!("{v}");
            } else {
                if report.frames == 1 {
                    let d = &report.detections[0];
                    for b in &d.balls {
                        println!(
                            "ball    px ({:.1}, {:.1})  field ({:.3}, {:.3}) m  area {}",
                            b.pixel_x, b.pixel_y, b.x, b.y, b.area
                        );
                    }
                    for (tag, list) in [("home", &d.robots_home), ("away", &d.robots_away)] {
                        for r in list {
                            // A robot seen without its id patch has neither id nor heading:
                            // say so rather than print id 0 heading 0°.
                            let id = r.robot_id.map_or("-noid".to_string(), |n| n.to_string());
                            let heading = r
                                .orientation
                                .map_or("none".to_string(), |o| format!("{:.1}°", o.to_degrees()));
                            println!(
                                "{tag}{id}   px ({:.1}, {:.1})  field ({:.3}, {:.3}) m  heading {heading}  conf {:.2}",
                                r.pixel_x, r.pixel_y, r.x, r.y, r.confidence
                            );
                        }
                    }
                }
                println!(
                    "{} frame(s); per object: found, mean position, jitter (std over time)",
                    report.frames
                );
                for s in &report.stats {
                    println!(
                        "  {:<6} {:>6.2} %  ({:.3}, {:.3}) m  σ = ({:.2}, {:.2}) mm{}",
                        s.object,
                        s.found * 100.0,
                        s.mean[0],
                        s.mean[1],
                        s.jitter_mm[0],
                        s.jitter_mm[1],
                        s.heading_jitter_deg
                            .map_or(String::new(), |h| format!("  σθ = {h:.2}°"))
                    );
                }
                if let Some(r) = &report.ring {
                    println!(
                        "capture ring: {} captured, {} processed, {} dropped",
                        r.captured, r.processed, r.dropped
                    );
                }
                if let Some(a) = &annotate {
                    println!("annotated output: {}", a.display());
                }
            }
        }
        VisionCommand::Adaptive {
            frames,
            ramp,
            intervals,
            json,
        } => {
            if frames == 0 || intervals == 0 || !ramp.is_finite() {
                return Err(usage(
                    "--frames and --intervals must be at least 1, --ramp a number",
                ));
            }
            let rows =
                robosoc_lab::vision::adaptive_eval(frames, ramp, intervals).map_err(runtime)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&rows).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                print!("{}", robosoc_lab::vision::adaptive_markdown(&rows));
            }
        }
        VisionCommand::Node {
            camera,
            listen,
            server,
            field,
            resolution,
            config,
            frames,
            quit_after_silence,
            source,
            thresholds,
            landmarks,
            realtime,
            json,
        } => {
            let mut cfg = build_config(&SetupArgs {
                home: None,
                away: None,
                field,
                seed: None,
                config,
                robot: None,
            })?;
            let preset = cfg.field_preset.clone();
            if let Some((w, h)) = resolution {
                cfg.camera.width = w;
                cfg.camera.height = h;
            }
            let listen = listen
                .or_else(|| cfg.vision.nodes.nodes.get(camera as usize).cloned())
                .ok_or_else(|| {
                    usage("--listen is needed (no vision.nodes entry for this camera)")
                })?;
            let server = server.unwrap_or_else(|| cfg.vision.nodes.listen.clone());
            let o = robosoc_runtime::node::NodeOptions {
                camera,
                listen: robosoc_league::udp::parse_addr("--listen", &listen).map_err(usage)?,
                server: robosoc_league::udp::parse_addr("--server", &server).map_err(usage)?,
                frames,
                quit_after_silence,
            };
            eprintln!("vision node {camera}: listening on {listen}, reporting to {server}");
            let s = match source {
                Some(path) => robosoc_runtime::node::run_real_node(
                    &cfg,
                    &o,
                    &robosoc_runtime::node::RealSource {
                        path,
                        thresholds: thresholds.expect("clap requires --thresholds"),
                        landmarks,
                        field: preset,
                        realtime,
                    },
                )
                .map_err(runtime)?,
                None => robosoc_runtime::node::run_node(&cfg, &o)?,
            };
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&s).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                println!(
                    "vision node {}: {} frames, {} full scans ({} asked by the server), {:.0} pixels per frame",
                    s.camera, s.frames, s.full_scans, s.scan_requests, s.mean_pixels
                );
            }
        }
        VisionCommand::Accuracy {
            frames,
            resolution,
            noise,
            json,
        } => {
            if frames == 0 {
                return Err(usage("--frames must be at least 1"));
            }
            if noise.iter().any(|n| !(n.is_finite() && *n >= 0.0)) {
                return Err(usage("--noise must be a non-negative number"));
            }
            let res = if resolution.is_empty() {
                default_res
            } else {
                resolution
            };
            let noise = if noise.is_empty() {
                vec![0.0, 3.0, 6.0]
            } else {
                noise
            };
            let rows = robosoc_lab::vision::accuracy(frames, &res, &noise).map_err(runtime)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&rows).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                print!("{}", robosoc_lab::vision::accuracy_markdown(&rows));
            }
        }
    }
    Ok(())
}

/// The frame of an image or video that `--frame N` or `--time T` picks (the first by default).
fn read_frame(
    image: &std::path::Path,
    frame: Option<usize>,
    time: Option<f64>,
) -> Result<image::RgbImage, Failure> {
    if time.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
        return Err(usage("--time must be 0 s or later"));
    }
    let mut src = robosoc_capture::open(image).map_err(runtime)?;
    let wanted = match (frame, time) {
        (Some(n), _) => n,
        (None, Some(t)) => {
            let fps = src.fps().ok_or_else(|| {
                usage(format!(
                    "{} has no frame rate: use --frame",
                    image.display()
                ))
            })?;
            (t * fps).round() as usize
        }
        (None, None) => 0,
    };
    let mut img = None;
    for k in 0..=wanted {
        img = src.next_frame().map_err(runtime)?;
        if img.is_none() {
            return Err(usage(format!(
                "{} has {k} frame(s); frame {wanted} is past its end",
                image.display()
            )));
        }
    }
    img.ok_or_else(|| runtime(format!("no frame in {}", image.display())))
}
