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

/// A panel: its y-axis label, the columns it draws, and whether its range is robust
/// (spikes beyond the bulk are clipped and marked, see `robust_range`).
struct Panel<'a> {
    label: String,
    names: Vec<&'a String>,
    robust: bool,
}

/// A unit for an axis label: the known one, "-" where none is known (the test bench is
/// normalized, its r, y and u carry none).
fn unit_or_dash(unit: Option<&str>) -> &str {
    unit.unwrap_or("-")
}

/// One column of panels per (title, trajectories); `switch_times` are marked in every panel,
/// named `mark` in the legend ("switch" for the paper's plant switches, "move" for a process
/// scenario's moves).
/// Axis labels carry the units the trajectories know (model descriptions or `[units]`).
pub fn scenario_figure(
    path: &Path,
    columns: &[(&str, &Trajectories)],
    signals: &MetricsEntry,
    switch_times: &[f64],
    mark: &str,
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
    let first = columns.first().map(|(_, t)| *t);
    let unit = |name: &str| first.and_then(|t| t.unit(name));
    let (y_unit, u_unit) = (unit(&signals.output), unit(&signals.control));
    let mut panels = vec![
        Panel {
            label: format!("set-point r, output y ({})", unit_or_dash(y_unit)),
            names: vec![&signals.setpoint, &signals.output],
            robust: false,
        },
        // u spikes at a switch (bumpless = false) by far more than it moves otherwise: a
        // robust range keeps u itself readable, the spikes are marked at the axis edge.
        Panel {
            label: format!("control signal u ({})", unit_or_dash(u_unit)),
            names: vec![&signals.control],
            robust: true,
        },
    ];
    if !gains.is_empty() {
        // Kp in u per y, Ki per s^lambda more, Kd per s^mu less.
        let label = match (y_unit, u_unit) {
            (Some(y), Some(u)) => format!("Kp ({u}/{y}), Ki (·s^-λ), Kd (·s^μ)"),
            _ => "Kp (-), Ki (s^-λ), Kd (s^μ)".into(),
        };
        panels.push(Panel {
            label,
            names: gains,
            robust: false,
        });
    }
    if !orders.is_empty() {
        panels.push(Panel {
            label: "orders λ, μ (-)".into(),
            names: orders,
            robust: false,
        });
    }
    let width = (760 + LEGEND_WIDTH) * columns.len() as u32;
    let height = 230 * panels.len() as u32 + 40;
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    // The same y range in every column, so PID and FOPID compare at a glance.
    let ranges: Vec<(f64, f64)> = panels
        .iter()
        .map(|panel| {
            let values: Vec<f64> = columns
                .iter()
                .flat_map(|(_, traj)| panel.names.iter().filter_map(|n| traj.column(n)))
                .flatten()
                .filter(|v| v.is_finite())
                .collect();
            if panel.robust {
                robust_range(&values)
            } else {
                full_range(&values)
            }
        })
        .collect();
    let areas = root.split_evenly((1, columns.len()));
    for (area, (title, traj)) in areas.iter().zip(columns) {
        let area = area.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let time = traj.column("time").unwrap_or_default();
        let rows = area.split_evenly((panels.len(), 1));
        for ((row, panel), range) in rows.iter().zip(&panels).zip(&ranges) {
            let series: Vec<Series> = panel
                .names
                .iter()
                .filter_map(|n| {
                    traj.column(n).map(|c| Series {
                        name: n.to_string(),
                        values: c,
                        steps: traj.is_whole(n),
                    })
                })
                .collect();
            panel_plot(row, &panel.label, &time, &series, *range, switch_times, mark)?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// The smallest and largest finite value ((inf, -inf) for none).
fn full_range(values: &[f64]) -> (f64, f64) {
    values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)))
}

/// The full range, unless a few values lie far outside the bulk: then the bulk (1st to
/// 99th percentile) widened by its span on each side, and what lies beyond is drawn at the
/// edge with a mark (`panel_plot`).
pub fn robust_range(values: &[f64]) -> (f64, f64) {
    let (lo, hi) = full_range(values);
    if values.len() < 100 {
        return (lo, hi);
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    let (q1, q99) = (at(0.01), at(0.99));
    let span = (q99 - q1).max(1e-9 * q99.abs().max(1.0));
    (lo.max(q1 - span), hi.min(q99 + span))
}

/// One curve of a panel.
struct Series {
    name: String,
    values: Vec<f64>,
    /// An Integer or Boolean variable: drawn as steps (held between samples), not ramps.
    steps: bool,
}

/// Without a `[metrics]` table: one panel per recorded variable (the first `MAX_PANELS`), a column
/// per run; each labelled with its unit, Integer and Boolean variables drawn as steps.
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
            let range = full_range(&values.iter().copied().filter(|v| v.is_finite()).collect::<Vec<_>>());
            let label = match traj.unit(name) {
                Some(u) => format!("{name} ({u})"),
                None => name.to_string(),
            };
            let series = [Series {
                name: name.to_string(),
                values,
                steps: traj.is_whole(name),
            }];
            panel_plot(panel, &label, &time, &series, range, &[], "")?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn panel_plot(
    area: &DrawingArea<SVGBackend, Shift>,
    label: &str,
    time: &[f64],
    series: &[Series],
    (mut lo, mut hi): (f64, f64),
    switch_times: &[f64],
    mark: &str,
) -> Result<(), MasterError> {
    if time.is_empty() {
        return Ok(());
    }
    let (t0, t1) = (time[0], time[time.len() - 1].max(time[0] + 1e-9));
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    // Values beyond [lo, hi] (a robust range) are drawn at its edge and marked.
    let (clip_lo, clip_hi) = (lo, hi);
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
    let mut clipped: Vec<(f64, f64, f64)> = Vec::new();
    for (i, s) in series.iter().enumerate() {
        let color = crate::palette::pick(i);
        let mut points = thin(time, &s.values, buckets);
        if s.steps {
            points = held(&points);
        }
        for &(t, v) in &points {
            if v > clip_hi || v < clip_lo {
                clipped.push((t, v, if v > clip_hi { clip_hi } else { clip_lo }));
            }
        }
        let points: Vec<(f64, f64)> = points
            .into_iter()
            .map(|(t, v)| (t, v.clamp(clip_lo, clip_hi)))
            .collect();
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
        legend.push((s.name.clone(), color, dashed));
    }
    if !clipped.is_empty() {
        // A triangle at the edge where a value lies beyond it, pointing the way it goes.
        chart
            .draw_series(clipped.iter().map(|&(t, v, edge)| {
                let up = v > edge;
                let y = if up { edge + 0.5 * pad } else { edge - 0.5 * pad };
                TriangleMarker::new((t, y), if up { 5 } else { -5 }, BLACK.filled())
            }))
            .map_err(plot_err)?;
    }
    if !switch_times.is_empty() {
        legend.push((mark.into(), SWITCH.to_rgba(), true));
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
    if !clipped.is_empty() {
        let (min, max) = clipped
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, v, _)| {
                (a.min(v), b.max(v))
            });
        let y = 20 + 18 * legend.len() as i32;
        legend_area
            .draw(&TriangleMarker::new((15, y), 5, BLACK.filled()))
            .map_err(plot_err)?;
        legend_area
            .draw(&Text::new("beyond the axis:", (32, y - 6), ("sans-serif", 12)))
            .map_err(plot_err)?;
        let range = if min.is_finite() && max.is_finite() && min < clip_lo && max > clip_hi {
            format!("{} .. {}", crate::out::number(min, 3), crate::out::number(max, 3))
        } else if max > clip_hi {
            format!("up to {}", crate::out::number(max, 3))
        } else {
            format!("down to {}", crate::out::number(min, 3))
        };
        legend_area
            .draw(&Text::new(range, (32, y + 8), ("sans-serif", 12)))
            .map_err(plot_err)?;
    }
    Ok(())
}

/// A sampled Integer or Boolean drawn as it is: held from each sample to the next.
fn held(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * points.len());
    for (k, &(t, v)) in points.iter().enumerate() {
        if k > 0 && points[k - 1].1 != v {
            out.push((t, points[k - 1].1));
        }
        out.push((t, v));
    }
    out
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

/// One controller's values of the process metrics, one per realization, for `process_figure`.
pub struct ProcessSeries {
    pub name: String,
    /// Per realization (by seed): ITAE, largest |e| after a move, TV(u), time at the
    /// limits, largest overshoot (in the output's unit); NaN where undefined.
    pub values: Vec<[f64; 5]>,
}

/// The process metrics over the realizations: a panel per metric, a marker per
/// realization and controller (in the process's units), and the ITAE over the first
/// series' (the fixed PID's) in the last panel.
pub fn process_figure(
    path: &Path,
    title: &str,
    series: &[ProcessSeries],
    y_unit: &str,
    u_unit: &str,
) -> Result<(), MasterError> {
    let labels = [
        format!("ITAE over the segments ({y_unit} s^2)"),
        format!("largest |e| after a move ({y_unit})"),
        format!("total variation of u ({u_unit})"),
        "time at the limits (s)".to_string(),
        format!("largest overshoot ({y_unit})"),
        "ITAE / the fixed PID's (-)".to_string(),
    ];
    let n = series.iter().map(|s| s.values.len()).max().unwrap_or(0);
    if n == 0 {
        return Ok(());
    }
    let root = SVGBackend::new(path, (760 + LEGEND_WIDTH, 230 * labels.len() as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
    let reference = series.first();
    for (p, (area, label)) in root.split_evenly((labels.len(), 1)).iter().zip(&labels).enumerate() {
        // (series index, realization, value)
        let points: Vec<(usize, usize, f64)> = series
            .iter()
            .enumerate()
            .skip(if p == 5 { 1 } else { 0 })
            .flat_map(|(i, s)| {
                s.values.iter().enumerate().map(move |(k, v)| {
                    let value = if p == 5 {
                        reference.map_or(f64::NAN, |r| v[0] / r.values.get(k).map_or(f64::NAN, |x| x[0]))
                    } else {
                        v[p]
                    };
                    (i, k, value)
                })
            })
            .filter(|x| x.2.is_finite())
            .collect();
        let (mut lo, mut hi) = full_range(&points.iter().map(|x| x.2).collect::<Vec<_>>());
        if p == 5 {
            (lo, hi) = (lo.min(1.0), hi.max(1.0));
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.08).max(1e-3);
        let (plot_area, legend_area) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(LEGEND_WIDTH));
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(8)
            .margin_right(16)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(0.5..n as f64 + 0.5, (lo - pad)..(hi + pad))
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc("realization")
            .y_desc(label.as_str())
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| compact(*y))
            .draw()
            .map_err(plot_err)?;
        if p == 5 {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(0.5, 1.0), (n as f64 + 0.5, 1.0)],
                    6,
                    4,
                    BLACK.stroke_width(1),
                ))
                .map_err(plot_err)?;
        }
        // Markers of different shapes as well as colours: the series stay apart in grey.
        for &(i, k, v) in &points {
            let at = ((k + 1) as f64, v);
            let color = crate::palette::pick(i);
            match i % 3 {
                0 => chart.draw_series(std::iter::once(Circle::new(at, 4, color.filled()))),
                1 => chart.draw_series(std::iter::once(TriangleMarker::new(at, 5, color.filled()))),
                _ => chart.draw_series(std::iter::once(Cross::new(at, 4, color.stroke_width(2)))),
            }
            .map_err(plot_err)?;
        }
        for (i, s) in series.iter().enumerate().skip(if p == 5 { 1 } else { 0 }) {
            let y = 20 + 18 * i as i32;
            let color = crate::palette::pick(i);
            match i % 3 {
                0 => legend_area.draw(&Circle::new((15, y), 4, color.filled())),
                1 => legend_area.draw(&TriangleMarker::new((15, y), 5, color.filled())),
                _ => legend_area.draw(&Cross::new((15, y), 4, color.stroke_width(2))),
            }
            .map_err(plot_err)?;
            legend_area
                .draw(&Text::new(s.name.clone(), (32, y - 6), ("sans-serif", 12)))
                .map_err(plot_err)?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// An axis number in at most about six characters: 123456 as 1.23e5, 0.25 as 0.25.
fn compact(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_few_spikes_are_clipped_a_real_excursion_is_not() {
        // u about 1 with three samples of a switching spike at -30 and +20.
        let mut u: Vec<f64> = (0..1000).map(|k| 1.0 + 0.5 * (k as f64 * 0.01).sin()).collect();
        u[100] = -30.0;
        u[500] = 20.0;
        u[501] = 15.0;
        let (lo, hi) = robust_range(&u);
        assert!(lo > -2.0 && hi < 4.0, "spikes clipped: {lo}..{hi}");
        assert!(lo <= 0.5 && hi >= 1.5, "the bulk is inside: {lo}..{hi}");
        // A step to 20 that lasts (a tenth of the run) is no spike: the full range.
        let mut v: Vec<f64> = (0..1000).map(|k| 1.0 + 0.5 * (k as f64 * 0.01).sin()).collect();
        v[..100].iter_mut().for_each(|x| *x = 20.0);
        assert_eq!(robust_range(&v).1, 20.0);
    }

    #[test]
    fn an_integer_is_drawn_held_between_samples() {
        let points = [(0.0, 1.0), (1.0, 1.0), (2.0, 3.0), (3.0, 3.0)];
        // 1 until t = 2, then a vertical edge to 3: no ramp from (1, 1) to (2, 3).
        assert_eq!(
            held(&points),
            vec![(0.0, 1.0), (1.0, 1.0), (2.0, 1.0), (2.0, 3.0), (3.0, 3.0)]
        );
    }
}
