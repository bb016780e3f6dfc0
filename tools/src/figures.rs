//! SVG figures: the paper's Figs. 3-10 (GA-optimal controller parameters as dots against
//! each family's parameter, the RBF network's curve through them over the continuous
//! range) and the full-versus-reduced unit step responses.

use crate::pipeline::{plant_seed, progress, reduce_one, MapScheduler, RbfScheduler, ReducedPlant, TunedFile};
use anyhow::{Context, Result};
use controller_science::fopid::FopidParams;
use plant_science::{step_response, Family, Plant, ReductionOptions};
use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Points of each curve between the grid values (P1: every integer n), plus the grid values
/// themselves, so the curve passes through the x of every dot and between them is smooth.
const CURVE_POINTS: usize = 241;

const BLUE_DOT: RGBColor = crate::palette::BLUE;
const RED_LINE: RGBColor = crate::palette::VERMILLION;
const GREEN_LINE: RGBColor = crate::palette::BLUISH_GREEN;

pub fn write_all(
    reduced: &[ReducedPlant],
    tuned: &TunedFile,
    rbf: &RbfScheduler,
    maps: &MapScheduler,
    out: &Path,
    quiet: bool,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Vec::new();
    let curves = rbf_curves(rbf, maps, quiet)?;
    for (family, curve) in Family::TEST_BENCH.iter().zip(&curves) {
        for fractional in [true, false] {
            let name = format!(
                "{}-{}.svg",
                if fractional { "fopid" } else { "pid" },
                family.to_string().to_lowercase()
            );
            let path = out.join(name);
            controller_figure(&path, *family, fractional, tuned, curve)
                .with_context(|| format!("cannot write {}", path.display()))?;
            written.push(path);
        }
    }
    let path = out.join("step-responses.svg");
    step_figure(&path, reduced).with_context(|| format!("cannot write {}", path.display()))?;
    written.push(path);
    Ok(written)
}

/// The networks' outputs along each family's continuous parameter range: the paper's RBF
/// networks and the generalizing map.
struct Curve {
    parameter: Vec<f64>,
    pid: Vec<[f64; 3]>,
    fopid: Vec<[f64; 5]>,
    map_pid: Vec<[f64; 3]>,
    map_fopid: Vec<[f64; 5]>,
}

fn curve_parameters(family: Family) -> Vec<f64> {
    let grid = family.paper_grid();
    let (lo, hi) = (grid[0], grid[grid.len() - 1]);
    let mut v: Vec<f64> = match family {
        Family::P1 => (lo as usize..=hi as usize).map(|n| n as f64).collect(),
        Family::P3 => (0..CURVE_POINTS)
            .map(|i| (lo.ln() + (hi / lo).ln() * i as f64 / (CURVE_POINTS - 1) as f64).exp())
            .collect(),
        _ => (0..CURVE_POINTS)
            .map(|i| lo + (hi - lo) * i as f64 / (CURVE_POINTS - 1) as f64)
            .collect(),
    };
    v.extend_from_slice(grid);
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    v
}

fn rbf_curves(rbf: &RbfScheduler, maps: &MapScheduler, quiet: bool) -> Result<Vec<Curve>> {
    let jobs: Vec<(usize, Plant)> = Family::TEST_BENCH
        .iter()
        .enumerate()
        .flat_map(|(i, &f)| {
            curve_parameters(f).into_iter().map(move |p| {
                (
                    i,
                    Plant::TestBench {
                        family: f,
                        parameter: p,
                    },
                )
            })
        })
        .collect();
    let bar = progress(jobs.len(), "curves", quiet);
    let models: Vec<(usize, f64, plant_science::SoptdModel)> = jobs
        .par_iter()
        .enumerate()
        .map(|(k, (i, plant))| {
            let r = reduce_one(
                plant,
                &ReductionOptions {
                    seed: plant_seed(1, k),
                    ..Default::default()
                },
            );
            bar.inc(1);
            (*i, plant.parameter(), r.model)
        })
        .collect();
    bar.finish_and_clear();
    let mut curves: Vec<Curve> = (0..4)
        .map(|_| Curve {
            parameter: vec![],
            pid: vec![],
            fopid: vec![],
            map_pid: vec![],
            map_fopid: vec![],
        })
        .collect();
    for (i, p, m) in models {
        let c = &mut curves[i];
        c.parameter.push(p);
        let pid = rbf.pid_params(&m);
        let f = rbf.fopid_params(&m);
        c.pid.push([pid.kp, pid.ki, pid.kd]);
        c.fopid.push([f.kp, f.ki, f.kd, f.lambda, f.mu]);
        let nan = FopidParams::from_slice(&[f64::NAN; 5]);
        let mp = maps.pid.evaluate(&m).map_or(nan, |o| o.params);
        let mf = maps.fopid.evaluate(&m).map_or(nan, |o| o.params);
        c.map_pid.push([mp.kp, mp.ki, mp.kd]);
        c.map_fopid.push([mf.kp, mf.ki, mf.kd, mf.lambda, mf.mu]);
    }
    Ok(curves)
}

/// One process's unit step responses sampled every `h` for the step panels: its name, the
/// full process's and its SOPTD model's.
pub(crate) struct StepPair {
    pub name: String,
    pub full: Vec<f64>,
    pub soptd: Vec<f64>,
}

/// The members a panel shows: all when they fit the palette, else evenly spaced ones (the
/// first and the last among them), so no two curves share a colour.
pub(crate) fn shown_members<T>(members: &[T]) -> Vec<&T> {
    let n = members.len();
    let most = crate::palette::SERIES.len();
    if n <= most {
        return members.iter().collect();
    }
    (0..most)
        .map(|i| &members[(i as f64 * (n - 1) as f64 / (most - 1) as f64).round() as usize])
        .collect()
}

/// A step-response panel in `area`: the responses above (the full process solid, the SOPTD
/// model dashed, one colour per process) and their difference full - SOPTD below, where
/// curves that lie on each other come apart; the legend right of both. `note` goes under
/// the legend (how many members are shown).
pub(crate) fn step_panels(
    area: &DrawingArea<SVGBackend, Shift>,
    caption: &str,
    pairs: &[StepPair],
    h: f64,
    horizon: f64,
    y_label: &str,
    note: Option<String>,
) -> Result<()> {
    let (plot_area, legend_area) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(120));
    let height = plot_area.dim_in_pixel().1;
    let (top, bottom) = plot_area.split_vertically(height * 62 / 100);
    let pts = |v: &[f64]| {
        v.iter()
            .enumerate()
            .map(|(k, y)| (k as f64 * h, *y))
            .collect::<Vec<_>>()
    };
    let all = pairs.iter().flat_map(|p| p.full.iter().chain(&p.soptd));
    let (y_min, y_max) = all.fold((0.0f64, 0.0f64), |(a, b), &y| (a.min(y), b.max(y)));
    let span = (y_max - y_min).max(1e-9);
    let mut builder = ChartBuilder::on(&top);
    if !caption.is_empty() {
        builder.caption(caption, ("sans-serif", 16));
    }
    let mut chart = builder
        .margin(8)
        .margin_right(16)
        .x_label_area_size(25)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..horizon, (y_min - 0.06 * span)..(y_max + 0.06 * span))
        .map_err(plot_err)?;
    chart.configure_mesh().y_desc(y_label).draw().map_err(plot_err)?;
    let differences: Vec<Vec<f64>> = pairs
        .iter()
        .map(|p| p.full.iter().zip(&p.soptd).map(|(a, b)| a - b).collect())
        .collect();
    let worst = differences.iter().flatten().fold(0.0f64, |a, d| a.max(d.abs()));
    let d_max = (1.1 * worst).max(1e-6 * span);
    let mut diff_chart = ChartBuilder::on(&bottom)
        .margin(8)
        .margin_right(16)
        .x_label_area_size(30)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..horizon, -d_max..d_max)
        .map_err(plot_err)?;
    diff_chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("full - SOPTD")
        // A tick at 0 computed as -1e-17 reads 0.
        .y_label_formatter(&|v| crate::out::number(if v.abs() < 1e-9 * d_max { 0.0 } else { *v }, 3))
        .draw()
        .map_err(plot_err)?;
    for (i, (p, d)) in pairs.iter().zip(&differences).enumerate() {
        let color = crate::palette::pick(i);
        chart
            .draw_series(LineSeries::new(pts(&p.full), color.stroke_width(2)))
            .map_err(plot_err)?;
        chart
            .draw_series(DashedLineSeries::new(pts(&p.soptd), 4, 3, color.stroke_width(1)))
            .map_err(plot_err)?;
        diff_chart
            .draw_series(LineSeries::new(pts(d), color.stroke_width(2)))
            .map_err(plot_err)?;
        let y = 30 + 15 * i as i32;
        legend_area
            .draw(&PathElement::new(vec![(2, y), (18, y)], color.stroke_width(2)))
            .map_err(plot_err)?;
        legend_area
            .draw(&Text::new(p.name.clone(), (22, y - 5), ("sans-serif", 11)))
            .map_err(plot_err)?;
    }
    let mut y = 30 + 15 * pairs.len() as i32 + 10;
    for line in note.into_iter().chain([
        "max |full - SOPTD|".to_string(),
        format!("= {}", crate::out::number(worst, 3)),
    ]) {
        legend_area
            .draw(&Text::new(line, (2, y - 5), ("sans-serif", 11)))
            .map_err(plot_err)?;
        y += 15;
    }
    Ok(())
}

pub(crate) fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plotting failed: {e:?}")
}

/// How a legend entry is drawn: a dot, a line or a dashed line in its colour.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Mark {
    Dot,
    Line,
    Dashed,
}

/// A legend in a strip of its own (so it covers no point): each entry its mark in its
/// colour, then its name, `spacing` pixels apart from `left` on.
pub(crate) fn legend_strip(
    strip: &DrawingArea<SVGBackend, Shift>,
    entries: &[(&str, RGBColor, Mark)],
    left: i32,
    spacing: i32,
) -> Result<()> {
    for (i, (name, color, mark)) in entries.iter().enumerate() {
        let x = left + spacing * i as i32;
        match mark {
            Mark::Dot => strip
                .draw(&Circle::new((x + 10, 14), 4, color.filled()))
                .map_err(plot_err)?,
            Mark::Line => strip
                .draw(&PathElement::new(vec![(x, 14), (x + 20, 14)], color.stroke_width(2)))
                .map_err(plot_err)?,
            Mark::Dashed => {
                for k in 0..3 {
                    strip
                        .draw(&PathElement::new(
                            vec![(x + 8 * k, 14), (x + 8 * k + 5, 14)],
                            color.stroke_width(2),
                        ))
                        .map_err(plot_err)?;
                }
            }
        }
        strip
            .draw(&Text::new(name.to_string(), (x + 26, 7), ("sans-serif", 14)))
            .map_err(plot_err)?;
    }
    Ok(())
}

fn controller_figure(path: &Path, family: Family, fractional: bool, tuned: &TunedFile, curve: &Curve) -> Result<()> {
    let names: &[&str] = if fractional {
        &["Kp (-)", "Ki (s^-λ)", "Kd (s^μ)", "λ (-)", "μ (-)"]
    } else {
        &["Kp (-)", "Ki (1/s)", "Kd (s)"]
    };
    let height = 230 * names.len() as u32 + 40;
    let root = SVGBackend::new(path, (760, height)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let title = format!(
        "Optimal {} parameters for process {family} against its parameter {}",
        if fractional { "FOPID" } else { "PID" },
        family.parameter_name()
    );
    let root = root.titled(&title, ("sans-serif", 20)).map_err(plot_err)?;
    // The legend has a strip of its own above the panels: it covers no point.
    let (legend, body) = root.split_vertically(30);
    let entries: [(&str, RGBColor, Mark); 3] = [
        ("GA optimum (paper's grid)", BLUE_DOT, Mark::Dot),
        ("paper's RBF network", RED_LINE, Mark::Dashed),
        ("generalizing map", GREEN_LINE, Mark::Line),
    ];
    legend_strip(&legend, &entries, 40, 240)?;
    let panels = body.split_evenly((names.len(), 1));
    let points: Vec<(f64, Vec<f64>)> = tuned
        .plants
        .iter()
        .filter(|p| p.family == family.number())
        .map(|p| {
            (
                p.parameter,
                if fractional {
                    p.fopid.params.to_vec()
                } else {
                    p.pid.params.to_vec()[..3].to_vec()
                },
            )
        })
        .collect();
    for (j, (panel, name)) in panels.iter().zip(names).enumerate() {
        let line = |paper: bool| -> Vec<(f64, f64)> {
            curve
                .parameter
                .iter()
                .enumerate()
                .map(|(i, &p)| {
                    let v = match (fractional, paper) {
                        (true, true) => curve.fopid[i][j],
                        (false, true) => curve.pid[i][j],
                        (true, false) => curve.map_fopid[i][j],
                        (false, false) => curve.map_pid[i][j],
                    };
                    (p, v)
                })
                .collect()
        };
        let dots: Vec<(f64, f64)> = points.iter().map(|(p, v)| (*p, v[j])).collect();
        panel_plot(panel, family, name, &line(true), &line(false), &dots)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn panel_plot(
    area: &DrawingArea<SVGBackend, Shift>,
    family: Family,
    name: &str,
    paper: &[(f64, f64)],
    map: &[(f64, f64)],
    dots: &[(f64, f64)],
) -> Result<()> {
    let ys = paper
        .iter()
        .chain(map)
        .chain(dots)
        .map(|p| p.1)
        .filter(|v| v.is_finite());
    let (mut lo, mut hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
    let pad = ((hi - lo) * 0.1).max(1e-3);
    lo -= pad;
    hi += pad;
    let xs = paper.iter().chain(dots).map(|p| p.0);
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let xlabel = format!("{} ({})", family.parameter_name(), family.parameter_unit());
    let finite = |v: &[(f64, f64)]| v.iter().copied().filter(|p| p.1.is_finite()).collect::<Vec<_>>();
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(xlabel.as_str())
                .y_desc(name)
                .draw()
                .map_err(plot_err)?;
            chart
                .draw_series(LineSeries::new(finite(map), GREEN_LINE.stroke_width(2)))
                .map_err(plot_err)?;
            // Dashed over the map's line: where the two coincide both stay visible.
            chart
                .draw_series(DashedLineSeries::new(finite(paper), 8, 5, RED_LINE.stroke_width(2)))
                .map_err(plot_err)?;
            chart
                .draw_series(dots.iter().map(|&p| Circle::new(p, 4, BLUE_DOT.filled())))
                .map_err(plot_err)?;
        }};
    }
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(10)
        .margin_right(20)
        .x_label_area_size(35)
        .y_label_area_size(60);
    if family == Family::P3 {
        draw!(builder
            .build_cartesian_2d((x0..x1).log_scale(), lo..hi)
            .map_err(plot_err)?);
    } else {
        draw!(builder.build_cartesian_2d(x0..x1, lo..hi).map_err(plot_err)?);
    }
    Ok(())
}

fn step_figure(path: &Path, reduced: &[ReducedPlant]) -> Result<()> {
    let root = SVGBackend::new(path, (1100, 1100)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root
        .titled(
            "Unit step responses of the paper's 38 processes and of their reduced SOPTD models (eq. 1)",
            ("sans-serif", 20),
        )
        .map_err(plot_err)?;
    let (legend, body) = root.split_vertically(30);
    for (i, (text, dashed)) in [("full process", false), ("reduced SOPTD model", true)]
        .iter()
        .enumerate()
    {
        let x = 60 + 260 * i as i32;
        let style = BLACK.stroke_width(if *dashed { 1 } else { 2 });
        if *dashed {
            for k in 0..3 {
                legend
                    .draw(&PathElement::new(vec![(x + 8 * k, 14), (x + 8 * k + 5, 14)], style))
                    .map_err(plot_err)?;
            }
        } else {
            legend
                .draw(&PathElement::new(vec![(x, 14), (x + 21, 14)], style))
                .map_err(plot_err)?;
        }
        legend
            .draw(&Text::new(text.to_string(), (x + 28, 7), ("sans-serif", 14)))
            .map_err(plot_err)?;
    }
    legend
        .draw(&Text::new(
            "(one colour per process; below each panel the difference)".to_string(),
            (600, 7),
            ("sans-serif", 14),
        ))
        .map_err(plot_err)?;
    for (area, family) in body.split_evenly((2, 2)).iter().zip(Family::TEST_BENCH) {
        let members: Vec<&ReducedPlant> = reduced.iter().filter(|r| r.family == family.number()).collect();
        // Long enough for the slowest member to settle (2.5 residence times), no longer.
        let horizon = members
            .iter()
            .map(|r| 2.5 * r.model.residence_time())
            .fold(0.0, f64::max)
            .ceil();
        let h = horizon / 400.0;
        let shown = shown_members(&members);
        let pairs = shown
            .iter()
            .map(|r| {
                Ok(StepPair {
                    name: format!("{} = {}", family.parameter_name(), r.parameter),
                    full: step_response(&r.plant()?.process(), h, horizon),
                    soptd: step_response(&Plant::Soptd(r.model).process(), h, horizon),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let note = (shown.len() < members.len()).then(|| format!("{} of {} shown", shown.len(), members.len()));
        step_panels(area, &format!("{family}"), &pairs, h, horizon, "y (-)", note)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// `fopid offgrid`'s figure: J / J_GA - 1 of the scheduled controllers at the random
/// plants, against each family's parameter, map and paper network side by side. The legend
/// has its own strip above the panels, so it hides no point.
pub fn offgrid_figure(path: &Path, report: &crate::offgrid::OffgridReport) -> Result<()> {
    use crate::offgrid::Scheduled;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    const FLOOR: f64 = 1e-7;
    const CEIL: f64 = 1e3;
    /// A series: its name, colour, which result it shows, triangles (else circles).
    type Series = (
        &'static str,
        RGBColor,
        fn(&crate::offgrid::OffgridPoint) -> Scheduled,
        bool,
    );
    let series: [Series; 4] = [
        ("map, PID", BLUE_DOT, |p| p.map_pid, false),
        ("map, FOPID", crate::palette::BLUISH_GREEN, |p| p.map_fopid, true),
        ("paper network, PID", RED_LINE, |p| p.paper_pid, false),
        (
            "paper network, FOPID",
            crate::palette::REDDISH_PURPLE,
            |p| p.paper_fopid,
            true,
        ),
    ];
    let root = SVGBackend::new(path, (1100, 860)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root
        .titled(
            "Scheduled controller off the training grid: J / J_GA - 1 (log scale)",
            ("sans-serif", 20),
        )
        .map_err(plot_err)?;
    let (legend, body) = root.split_vertically(58);
    // Values outside the log axis are drawn on its edges; say so, and how many.
    let ratios = || {
        report
            .points
            .iter()
            .flat_map(|p| series.iter().map(move |s| (s.2)(p).ratio))
    };
    let clipped_low = ratios().filter(|r| r - 1.0 <= FLOOR).count();
    // A diverged loop's ratio is capped at 1e3 (`mapfit::j_ratio`): it sits on the top edge.
    let clipped_high = ratios().filter(|r| r - 1.0 >= CEIL - 1.0).count();
    legend
        .draw(&Text::new(
            format!(
                "bottom edge: {clipped_low} values with J / J_GA - 1 <= 1e-7 (J within 1e-7 of the GA's, or below it), drawn at 1e-7; \
                 top edge: {clipped_high} diverged (>= 1e3)"
            ),
            (60, 36),
            ("sans-serif", 14),
        ))
        .map_err(plot_err)?;
    for (i, (name, color, _, triangle)) in series.iter().enumerate() {
        let x = 60 + 250 * i as i32;
        let style = color.filled();
        if *triangle {
            legend.draw(&TriangleMarker::new((x, 18), 6, style)).map_err(plot_err)?;
        } else {
            legend.draw(&Circle::new((x, 18), 5, style)).map_err(plot_err)?;
        }
        legend
            .draw(&Text::new(name.to_string(), (x + 12, 10), ("sans-serif", 16)))
            .map_err(plot_err)?;
    }
    for (area, family) in body.split_evenly((2, 2)).iter().zip(Family::TEST_BENCH) {
        let pts: Vec<&crate::offgrid::OffgridPoint> =
            report.points.iter().filter(|p| p.family == family.number()).collect();
        let (lo, hi) = family.parameter_range();
        let caption = format!("{family}: {} in [{}, {}]", family.parameter_name(), lo, hi);
        // A margin below the range's start so the first points do not sit on the axis.
        let lo = if family == Family::P4 { lo } else { lo * 0.9 };
        let mut builder = ChartBuilder::on(area);
        builder
            .caption(caption, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(70);
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(format!(
                        "{} ({})",
                        family.parameter_name(),
                        family.parameter_unit()
                    ))
                    .y_desc("J / J_GA - 1 (-)")
                    .y_label_formatter(&|v| format!("{v:.0e}"))
                    .draw()
                    .map_err(plot_err)?;
                for (_, color, pick, triangle) in &series {
                    let at = |p: &&crate::offgrid::OffgridPoint| {
                        let r = pick(p).ratio;
                        (p.parameter, (r - 1.0).clamp(FLOOR, CEIL))
                    };
                    if *triangle {
                        chart
                            .draw_series(pts.iter().map(|p| TriangleMarker::new(at(p), 5, color.filled())))
                            .map_err(plot_err)?;
                    } else {
                        chart
                            .draw_series(pts.iter().map(|p| Circle::new(at(p), 4, color.filled())))
                            .map_err(plot_err)?;
                    }
                }
            }};
        }
        if family == Family::P3 {
            draw!(builder
                .build_cartesian_2d((lo..hi * 1.1).log_scale(), (FLOOR..CEIL * 3.0).log_scale())
                .map_err(plot_err)?);
        } else {
            draw!(builder
                .build_cartesian_2d(lo..hi * 1.02, (FLOOR..CEIL * 3.0).log_scale())
                .map_err(plot_err)?);
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
