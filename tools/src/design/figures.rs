//! The design's figures: the controller parameters against the user's scheduling variable
//! (GA optima as dots, the map's schedule between them as a line) and the step responses
//! of the full processes and their SOPTD models.

use super::file::SignalSpec;
use super::Design;
use crate::figures::{legend_strip, plot_err, shown_members, step_panels, Mark, StepPair};
use anyhow::{Context, Result};
use plant_science::{step_response, Plant, SoptdModel};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const PID_COLOR: RGBColor = crate::palette::VERMILLION;
const FOPID_COLOR: RGBColor = crate::palette::BLUE;
/// Map evaluations between two neighbouring points.
const BETWEEN: usize = 40;

/// One controller's dots (GA optima) and line (the map) in one panel.
type Series = (RGBColor, Vec<(f64, f64)>, Vec<(f64, f64)>);

pub fn write_all(design: &Design, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let schedule = dir.join("schedule.svg");
    schedule_figure(&schedule, design).with_context(|| format!("cannot write {}", schedule.display()))?;
    let steps = dir.join("steps.svg");
    step_figure(&steps, design).with_context(|| format!("cannot write {}", steps.display()))?;
    Ok(vec![schedule, steps])
}

/// The x of each design point (the scheduling variable, or the point's number) and its
/// axis label.
fn abscissa(design: &Design) -> (Vec<f64>, String) {
    let xs = design
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| p.point.at.unwrap_or((i + 1) as f64))
        .collect();
    let label = match &design.scheduling {
        Some(v) if v.unit.is_empty() => v.name.clone(),
        Some(v) => format!("{} ({})", v.name, v.unit),
        None if design.points.iter().all(|p| p.point.at.is_some()) => "at".into(),
        None => "operating point".into(),
    };
    (xs, label)
}

fn lerp(a: &SoptdModel, b: &SoptdModel, f: f64) -> SoptdModel {
    let mix = |x: f64, y: f64| x + (y - x) * f;
    SoptdModel {
        k: mix(a.k, b.k),
        l: mix(a.l, b.l),
        tau1: mix(a.tau1, b.tau1),
        tau2: mix(a.tau2, b.tau2),
    }
}

fn schedule_figure(path: &Path, design: &Design) -> Result<()> {
    let (xs, xlabel) = abscissa(design);
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&a, &b| xs[a].total_cmp(&xs[b]));
    // The map along the line between neighbouring points' SOPTD models: what the FMU
    // schedules as the process moves from one point to the next.
    let mut curve_x = Vec::new();
    let mut curve_pid = Vec::new();
    let mut curve_fopid = Vec::new();
    let maps = &design.scheduler.maps;
    for w in order.windows(2) {
        let (a, b) = (&design.points[w[0]].reduced.model, &design.points[w[1]].reduced.model);
        for k in 0..=BETWEEN {
            let f = k as f64 / BETWEEN as f64;
            let m = lerp(a, b, f);
            let (Some(p), Some(q)) = (maps.pid.evaluate(&m), maps.fopid.evaluate(&m)) else {
                continue;
            };
            curve_x.push(xs[w[0]] + (xs[w[1]] - xs[w[0]]) * f);
            curve_pid.push(p.params.to_vec());
            curve_fopid.push(q.params.to_vec());
        }
    }
    // Kp in u per y, Ki per s^lambda more, Kd per s^mu less (the process file's units).
    let names: [String; 5] = match (
        SignalSpec::unit_of(design.output.as_ref()),
        SignalSpec::unit_of(design.actuator.as_ref()),
    ) {
        (Some(y), Some(u)) => [
            format!("Kp ({u}/{y})"),
            format!("Ki ({u}/({y} s^λ))"),
            format!("Kd ({u} s^μ/{y})"),
            "λ (-)".into(),
            "μ (-)".into(),
        ],
        _ => ["Kp", "Ki (s^-λ)", "Kd (s^μ)", "λ (-)", "μ (-)"].map(String::from),
    };
    let root = SVGBackend::new(path, (760, 40 + 30 + 200 * names.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root
        .titled(
            &format!("{}: optimal controller parameters against {xlabel}", design.name),
            ("sans-serif", 20),
        )
        .map_err(plot_err)?;
    let (legend, body) = root.split_vertically(30);
    let entries = [
        ("PID: GA optimum", PID_COLOR, Mark::Dot),
        ("PID: map", PID_COLOR, Mark::Line),
        ("FOPID: GA optimum", FOPID_COLOR, Mark::Dot),
        ("FOPID: map", FOPID_COLOR, Mark::Dashed),
    ];
    legend_strip(&legend, &entries, 30, 175)?;
    let (x0, x1) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let pad = ((x1 - x0) * 0.04).max(1e-9);
    // Points spread over a factor of 4 or more (flows, speeds, loads) are read on a log
    // axis, where log-spaced points do not crowd at one end.
    let log_x = x0 > 0.0 && x1 / x0 >= 4.0;
    for (j, panel) in body.split_evenly((names.len(), 1)).iter().enumerate() {
        let mut series: Vec<Series> = Vec::new();
        for (fractional, color, curve) in [(false, PID_COLOR, &curve_pid), (true, FOPID_COLOR, &curve_fopid)] {
            if !fractional && j >= 3 {
                continue;
            }
            let dots = design
                .points
                .iter()
                .zip(&xs)
                .map(|(p, &x)| {
                    let c = if fractional { p.tuned.fopid } else { p.tuned.pid };
                    (x, c.params.to_vec()[j])
                })
                .collect();
            let line = curve_x.iter().zip(curve.iter()).map(|(&x, v)| (x, v[j])).collect();
            series.push((color, dots, line));
        }
        let ys = series.iter().flat_map(|s| s.1.iter().chain(&s.2).map(|p| p.1));
        let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
        let ypad = ((hi - lo) * 0.1).max(1e-3);
        let mut builder = ChartBuilder::on(panel);
        builder
            .margin(10)
            .margin_right(20)
            .x_label_area_size(35)
            .y_label_area_size(70);
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .disable_x_mesh()
                    .x_labels(12)
                    .x_label_formatter(&|x| crate::out::trimmed(*x))
                    .x_desc(xlabel.as_str())
                    .y_desc(names[j].as_str())
                    .draw()
                    .map_err(plot_err)?;
                for (color, dots, line) in series {
                    // The FOPID's map dashed over the PID's: where they coincide (Kp) both show.
                    if color == FOPID_COLOR {
                        chart
                            .draw_series(DashedLineSeries::new(line, 8, 5, color.stroke_width(2)))
                            .map_err(plot_err)?;
                    } else {
                        chart
                            .draw_series(LineSeries::new(line, color.stroke_width(2)))
                            .map_err(plot_err)?;
                    }
                    chart
                        .draw_series(dots.into_iter().map(|p| Circle::new(p, 4, color.filled())))
                        .map_err(plot_err)?;
                }
            }};
        }
        let y_range = lo - ypad..hi + ypad;
        if log_x {
            draw!(builder
                .build_cartesian_2d((x0 / 1.08..x1 * 1.08).log_scale(), y_range)
                .map_err(plot_err)?);
        } else {
            draw!(builder
                .build_cartesian_2d(x0 - pad..x1 + pad, y_range)
                .map_err(plot_err)?);
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn step_figure(path: &Path, design: &Design) -> Result<()> {
    let horizon = design
        .points
        .iter()
        .map(|p| 2.5 * p.reduced.model.residence_time())
        .fold(0.0, f64::max)
        .ceil();
    let h = horizon / 500.0;
    let shown = shown_members(&design.points);
    let pairs: Vec<StepPair> = shown
        .iter()
        .map(|p| StepPair {
            name: p.point.name.clone(),
            full: step_response(&p.point.process, h, horizon),
            soptd: step_response(&Plant::Soptd(p.reduced.model).process(), h, horizon),
        })
        .collect();
    let root = SVGBackend::new(path, (900, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root
        .titled(
            &format!(
                "{}: unit step responses, full process (solid) and SOPTD model (dashed)",
                design.name
            ),
            ("sans-serif", 18),
        )
        .map_err(plot_err)?;
    let y_label = match (
        SignalSpec::unit_of(design.output.as_ref()),
        SignalSpec::unit_of(design.actuator.as_ref()),
    ) {
        (Some(y), Some(u)) => format!("{} ({y}/{u})", output_name(design)),
        _ => "y (process units per unit input)".to_string(),
    };
    let note = (shown.len() < design.points.len()).then(|| format!("{} of {} shown", shown.len(), design.points.len()));
    step_panels(&root, "", &pairs, h, horizon, &y_label, note)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// The output's name for labels: the process file's, else "y".
fn output_name(design: &Design) -> String {
    design
        .output
        .as_ref()
        .map(|o| o.name.clone())
        .filter(|n| !n.is_empty())
        .unwrap_or_else(|| "y".into())
}
