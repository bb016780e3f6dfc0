//! SVG plots in the style of the paper's Figs. 11-12: set-point and output, control signal,
//! scheduled gains and orders, with the switch moments marked; one column per controller.

use super::run::Trajectories;
use super::tables::MetricsEntry;
use super::MasterError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

fn plot_err<E: std::fmt::Debug>(e: E) -> MasterError {
    MasterError::Io(format!("plotting failed: {e:?}"))
}

/// The switch marks: a colour no grid line has (the panels draw no vertical grid lines).
const SWITCH: RGBColor = RGBColor(148, 103, 189);

/// Width of the legend strip right of each panel: legends never cover the data.
const LEGEND_WIDTH: u32 = 150;

/// One column of panels per (title, trajectories); `switch_times` are marked in every panel.
pub fn scenario_figure(
    path: &Path,
    columns: &[(&str, &Trajectories)],
    signals: &MetricsEntry,
    switch_times: &[f64],
) -> Result<(), MasterError> {
    let gains: Vec<&String> = signals
        .schedule
        .iter()
        .filter(|s| !(s.ends_with("lambda") || s.ends_with("mu")))
        .collect();
    let orders: Vec<&String> = signals
        .schedule
        .iter()
        .filter(|s| s.ends_with("lambda") || s.ends_with("mu"))
        .collect();
    // The test bench is normalized (DC gain 1), so r, y and u carry no unit; Ki is per
    // s^lambda and Kd in s^mu.
    let mut panels: Vec<(String, Vec<&String>)> = vec![
        (
            "set-point r, output y (-)".into(),
            vec![&signals.setpoint, &signals.output],
        ),
        ("control signal u (-)".into(), vec![&signals.control]),
    ];
    if !gains.is_empty() {
        panels.push(("Kp (-), Ki (s^-λ), Kd (s^μ)".into(), gains));
    }
    if !orders.is_empty() {
        panels.push(("orders λ, μ (-)".into(), orders));
    }
    let width = (760 + LEGEND_WIDTH) * columns.len() as u32;
    let height = 230 * panels.len() as u32 + 40;
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    // The same y range in every column, so PID and FOPID compare at a glance.
    let ranges: Vec<(f64, f64)> = panels
        .iter()
        .map(|(_, names)| {
            columns
                .iter()
                .flat_map(|(_, traj)| names.iter().filter_map(|n| traj.column(n)))
                .flatten()
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
        })
        .collect();
    let areas = root.split_evenly((1, columns.len()));
    for (area, (title, traj)) in areas.iter().zip(columns) {
        let area = area.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let time = traj.column("time").unwrap_or_default();
        let rows = area.split_evenly((panels.len(), 1));
        for ((panel, (label, names)), range) in rows.iter().zip(&panels).zip(&ranges) {
            let series: Vec<(String, Vec<f64>)> = names
                .iter()
                .filter_map(|n| traj.column(n).map(|c| (n.to_string(), c)))
                .collect();
            panel_plot(panel, label, &time, &series, *range, switch_times)?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Without a `[metrics]` table: one panel per recorded variable (the first `MAX_PANELS`), a column
/// per run.
pub fn recorded_figure(path: &Path, columns: &[(&str, &Trajectories)]) -> Result<(), MasterError> {
    const MAX_PANELS: usize = 12;
    let Some((_, first)) = columns.first() else {
        return Ok(());
    };
    let names: Vec<&String> = first.names.iter().skip(1).take(MAX_PANELS).collect();
    if names.is_empty() {
        return Ok(());
    }
    let root = SVGBackend::new(
        path,
        (
            (760 + LEGEND_WIDTH) * columns.len() as u32,
            200 * names.len() as u32 + 40,
        ),
    )
    .into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    for (area, (title, traj)) in root.split_evenly((1, columns.len())).iter().zip(columns) {
        let area = area.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let time = traj.column("time").unwrap_or_default();
        for (panel, name) in area.split_evenly((names.len(), 1)).iter().zip(&names) {
            let values = traj.column(name).unwrap_or_default();
            let range = values
                .iter()
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            panel_plot(panel, name, &time, &[(name.to_string(), values)], range, &[])?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn panel_plot(
    area: &DrawingArea<SVGBackend, Shift>,
    label: &str,
    time: &[f64],
    series: &[(String, Vec<f64>)],
    (mut lo, mut hi): (f64, f64),
    switch_times: &[f64],
) -> Result<(), MasterError> {
    if time.is_empty() {
        return Ok(());
    }
    let (t0, t1) = (time[0], time[time.len() - 1].max(time[0] + 1e-9));
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    lo -= pad;
    hi += pad;
    let (plot_area, legend_area) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(LEGEND_WIDTH));
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(8)
        .margin_right(16)
        .x_label_area_size(30)
        .y_label_area_size(55)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(plot_err)?;
    // Horizontal grid lines only: a vertical line in a panel is a switch.
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("t (s)")
        .y_desc(label)
        .draw()
        .map_err(plot_err)?;
    for &ts in switch_times {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(ts, lo), (ts, hi)],
                6,
                4,
                SWITCH.stroke_width(2),
            ))
            .map_err(plot_err)?;
    }
    // Thin the polyline to about two points per pixel column: the SVG stays small and the
    // extremes (switching spikes) are kept by taking each bucket's min and max.
    let buckets = 1500usize;
    let mut legend: Vec<(String, RGBAColor, bool)> = Vec::new();
    for (i, (name, values)) in series.iter().enumerate() {
        let color = crate::palette::pick(i);
        let points = thin(time, values, buckets);
        // Every second series of a panel dashed, drawn over the one before: curves that
        // coincide (the PID's lambda = mu = 1) both stay visible.
        let dashed = i % 2 == 1;
        if dashed {
            chart
                .draw_series(DashedLineSeries::new(points, 8, 5, color.stroke_width(2)))
                .map_err(plot_err)?;
        } else {
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(2)))
                .map_err(plot_err)?;
        }
        legend.push((name.clone(), color, dashed));
    }
    if !switch_times.is_empty() {
        legend.push(("switch".into(), SWITCH.to_rgba(), true));
    }
    for (i, (name, color, dashed)) in legend.iter().enumerate() {
        let y = 20 + 18 * i as i32;
        let line: Vec<(i32, i32)> = vec![(4, y), (26, y)];
        if *dashed {
            legend_area
                .draw(&PathElement::new(vec![(4, y), (10, y)], color.stroke_width(2)))
                .map_err(plot_err)?;
            legend_area
                .draw(&PathElement::new(vec![(16, y), (22, y)], color.stroke_width(2)))
                .map_err(plot_err)?;
        } else {
            legend_area
                .draw(&PathElement::new(line, color.stroke_width(2)))
                .map_err(plot_err)?;
        }
        legend_area
            .draw(&Text::new(name.clone(), (32, y - 6), ("sans-serif", 12)))
            .map_err(plot_err)?;
    }
    Ok(())
}

fn thin(time: &[f64], values: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = time.len().min(values.len());
    if n <= 2 * buckets {
        return (0..n).map(|k| (time[k], values[k])).collect();
    }
    let per = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let (mut kmin, mut kmax) = (start, start);
        for k in start..end {
            if values[k] < values[kmin] {
                kmin = k;
            }
            if values[k] > values[kmax] {
                kmax = k;
            }
        }
        let (a, b) = if kmin <= kmax { (kmin, kmax) } else { (kmax, kmin) };
        out.push((time[a], values[a]));
        if b != a {
            out.push((time[b], values[b]));
        }
    }
    out
}
