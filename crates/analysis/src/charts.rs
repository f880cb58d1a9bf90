//! The match-analysis charts [App. C, spec `system.md` §2.7] as SVG (plotters): work per robot
//! over equal time intervals (line), each robot's share of the total work (pie), distance
//! travelled stacked by team (bar), any series against another, and the field with a heat map
//! of positions and trajectories.

use plotters::prelude::*;
use std::path::Path;

use crate::{panels_svg, Error, Panel, Series};

fn err(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> Error + '_ {
    move |e| Error::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// A palette that tells up to twelve robots apart.
pub fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 12] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
        RGBColor(0, 0, 128),
        RGBColor(128, 0, 0),
    ];
    C[i % C.len()]
}

/// A single line chart.
pub fn line_svg(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: Vec<Series>,
) -> Result<(), Error> {
    panels_svg(
        path,
        x_label,
        &[Panel {
            title: title.into(),
            y_label: y_label.into(),
            series,
        }],
    )
}

/// A pie chart of non-negative shares; each slice is labelled with its percentage.
pub fn pie_svg(path: &Path, title: &str, slices: &[(String, f64)]) -> Result<(), Error> {
    let e = err(path);
    let total: f64 = slices.iter().map(|s| s.1.max(0.0)).sum();
    let root = SVGBackend::new(path, (720, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    root.draw(&Text::new(
        title.to_string(),
        (20, 16),
        ("sans-serif", 18).into_font(),
    ))
    .map_err(|x| e(&x))?;
    let (cx, cy, r) = (260.0, 280.0, 200.0);
    let mut a0 = -std::f64::consts::FRAC_PI_2;
    for (i, (name, v)) in slices.iter().enumerate() {
        let share = if total > 0.0 { v.max(0.0) / total } else { 0.0 };
        let a1 = a0 + share * std::f64::consts::TAU;
        let steps = ((share * 180.0).ceil() as usize).max(1);
        let mut pts = vec![(cx as i32, cy as i32)];
        for k in 0..=steps {
            let a = a0 + (a1 - a0) * k as f64 / steps as f64;
            pts.push(((cx + r * a.cos()) as i32, (cy + r * a.sin()) as i32));
        }
        if share > 0.0 {
            root.draw(&Polygon::new(pts, colour(i).filled()))
                .map_err(|x| e(&x))?;
        }
        let y = 60 + 24 * i as i32;
        root.draw(&Rectangle::new(
            [(500, y), (516, y + 16)],
            colour(i).filled(),
        ))
        .map_err(|x| e(&x))?;
        root.draw(&Text::new(
            format!("{name}: {:.1} %", 100.0 * share),
            (524, y + 2),
            ("sans-serif", 14).into_font(),
        ))
        .map_err(|x| e(&x))?;
        a0 = a1;
    }
    root.present().map_err(|x| e(&x))
}

/// A bar per group (team), stacked by its members (robots).
pub fn stacked_bar_svg(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[(String, Vec<(String, f64)>)],
) -> Result<(), Error> {
    let e = err(path);
    let top = groups
        .iter()
        .map(|g| g.1.iter().map(|m| m.1.max(0.0)).sum::<f64>())
        .fold(0.0, f64::max)
        .max(1e-9)
        * 1.1;
    let root = SVGBackend::new(path, (720, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let n = groups.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(32)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..n, 0.0..top)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_desc(y_label)
        .x_labels(0)
        .draw()
        .map_err(|x| e(&x))?;
    let mut legend_done = Vec::new();
    for (gi, (_, members)) in groups.iter().enumerate() {
        let mut base = 0.0;
        for (mi, (name, v)) in members.iter().enumerate() {
            let v = v.max(0.0);
            let c = colour(mi);
            let s = chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(gi as f64 + 0.2, base), (gi as f64 + 0.8, base + v)],
                    c.filled(),
                )))
                .map_err(|x| e(&x))?;
            if !legend_done.contains(&mi) {
                legend_done.push(mi);
                s.label(name.clone()).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled())
                });
            }
            base += v;
        }
        // The group's name and total above its bar.
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{} ({base:.2})", groups[gi].0),
                (gi as f64 + 0.25, base + top * 0.04),
                ("sans-serif", 14).into_font(),
            )))
            .map_err(|x| e(&x))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

/// The field (length × width m, centre origin) with an optional heat map (row-major counts,
/// `cells.0` columns along x by `cells.1` rows along y) and trajectories.
pub fn field_svg(
    path: &Path,
    title: &str,
    field: (f64, f64),
    heat: Option<(&[f64], (usize, usize))>,
    tracks: &[(String, Vec<(f64, f64)>)],
) -> Result<(), Error> {
    let e = err(path);
    let (hl, hw) = (field.0 / 2.0, field.1 / 2.0);
    let w = 900u32;
    let h = ((w as f64 - 80.0) * field.1 / field.0) as u32 + 80;
    let root = SVGBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(28)
        .y_label_area_size(40)
        .build_cartesian_2d(-hl..hl, -hw..hw)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()
        .map_err(|x| e(&x))?;
    if let Some((counts, (nx, ny))) = heat {
        let max = counts.iter().copied().fold(0.0, f64::max).max(1e-12);
        let (dx, dy) = (field.0 / nx as f64, field.1 / ny as f64);
        chart
            .draw_series(
                (0..ny)
                    .flat_map(|j| (0..nx).map(move |i| (i, j)))
                    .filter_map(|(i, j)| {
                        let v = counts.get(j * nx + i).copied().unwrap_or(0.0) / max;
                        (v > 0.0).then(|| {
                            let x0 = -hl + i as f64 * dx;
                            let y0 = -hw + j as f64 * dy;
                            Rectangle::new(
                                [(x0, y0), (x0 + dx, y0 + dy)],
                                RGBColor(255, (230.0 * (1.0 - v)) as u8, 0)
                                    .mix(0.25 + 0.75 * v)
                                    .filled(),
                            )
                        })
                    }),
            )
            .map_err(|x| e(&x))?;
    }
    // Field outline, halfway line.
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw), (-hl, -hw)],
            BLACK.stroke_width(2),
        )))
        .map_err(|x| e(&x))?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, -hw), (0.0, hw)],
            BLACK.mix(0.5),
        )))
        .map_err(|x| e(&x))?;
    for (i, (name, pts)) in tracks.iter().enumerate() {
        let c = colour(i);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(1)))
            .map_err(|x| e(&x))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], c));
    }
    if !tracks.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))
}

/// Writes the chart `draw` makes to `path`: SVG, or PNG (rendered from the SVG by resvg with
/// the system's fonts) when the path ends in `.png`.
pub fn write_chart(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), Error>,
) -> Result<(), Error> {
    let png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        return draw(path);
    }
    let svg_path = path.with_extension("svg.part");
    let result = draw(&svg_path).and_then(|_| {
        let svg = std::fs::read_to_string(&svg_path).map_err(|source| Error::Read {
            path: svg_path.clone(),
            source,
        })?;
        svg_to_png(&svg, path)
    });
    std::fs::remove_file(&svg_path).ok();
    result
}

/// Renders SVG text to a PNG file.
pub fn svg_to_png(svg: &str, path: &Path) -> Result<(), Error> {
    let mut opt = resvg::usvg::Options::default();
    let db = opt.fontdb_mut();
    db.load_system_fonts();
    // The charts ask for "sans-serif"; map it to a sans face this machine has (fontdb's own
    // default, Arial, is rarely installed on Linux).
    let sans = db
        .faces()
        .flat_map(|f| f.families.iter().map(|(name, _)| name.clone()))
        .find(|n| n == "DejaVu Sans" || n == "Liberation Sans" || n.contains("Sans"));
    if let Some(name) = sans {
        db.set_sans_serif_family(name);
    }
    let tree = resvg::usvg::Tree::from_str(svg, &opt).map_err(Error::Svg)?;
    let size = tree.size().to_int_size();
    let mut pixmap =
        resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or(Error::EmptyChart)?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    pixmap.save_png(path).map_err(|e| Error::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_chart_writes_an_svg_naming_its_parts() {
        let dir = std::env::temp_dir().join(format!("robosoc-charts-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("pie.svg");
        pie_svg(
            &p,
            "work share",
            &[("home 1".into(), 3.0), ("home 2".into(), 1.0)],
        )
        .unwrap();
        let s = std::fs::read_to_string(&p).unwrap();
        assert!(
            s.contains("home 1: 75.0 %") && s.contains("home 2: 25.0 %"),
            "{s}"
        );
        let b = dir.join("bar.svg");
        stacked_bar_svg(
            &b,
            "distance",
            "m",
            &[
                (
                    "home".into(),
                    vec![("robot 0".into(), 5.0), ("robot 1".into(), 7.0)],
                ),
                ("away".into(), vec![("robot 0".into(), 4.0)]),
            ],
        )
        .unwrap();
        let s = std::fs::read_to_string(&b).unwrap();
        assert!(
            s.contains("robot 1") && s.contains("home") && s.contains("away"),
            "{s}"
        );
        let f = dir.join("field.svg");
        field_svg(
            &f,
            "heat map",
            (1.5, 1.3),
            Some((&[0.0, 1.0, 2.0, 0.0], (2, 2))),
            &[("home 1".into(), vec![(0.0, 0.0), (0.5, 0.2)])],
        )
        .unwrap();
        assert!(std::fs::read_to_string(&f).unwrap().contains("home 1"));
        // PNG through the same drawing code.
        let png = dir.join("pie.png");
        write_chart(&png, |p| pie_svg(p, "share", &[("a".into(), 1.0)])).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(!dir.join("pie.svg.part").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
