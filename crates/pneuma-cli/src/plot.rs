//! SVG plots (plotters): the step response like the paper's Fig. 3.

use plotters::prelude::*;
use pneuma_core::{Params, Run, Trajectory};
use std::path::Path;

/// x, x_a, x_b against t with the setpoint and the settling band.
pub fn step_response(
    path: &Path,
    params: &Params,
    run: &Run,
    tr: &Trajectory,
) -> anyhow::Result<()> {
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let t_end = params.simulation.t_end;
    let y_max = tr.x.iter().cloned().fold(params.setpoint.target, f64::max) * 1.1 + 1e-6;
    let y_min = tr.x_b.iter().cloned().fold(0.0, f64::min);
    let mut chart = ChartBuilder::on(&root)
        .caption("Step response", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_end, y_min..y_max)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("position (m)")
        .draw()?;
    let m = &run.metrics;
    let band =
        params.simulation.settling_band * (m.y_final - tr.x.first().copied().unwrap_or(0.0)).abs();
    for (edge, label) in [(m.y_final + band, "settling band"), (m.y_final - band, "")] {
        let s = chart.draw_series(LineSeries::new(
            [(0.0, edge), (t_end, edge)],
            RGBColor(180, 180, 180),
        ))?;
        if !label.is_empty() {
            s.label(label)
                .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], RGBColor(180, 180, 180)));
        }
    }
    let r = params.setpoint.target;
    chart
        .draw_series(LineSeries::new(
            [(0.0, r), (t_end, r)],
            BLACK.stroke_width(1),
        ))?
        .label("setpoint")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK));
    for (ys, name, color) in [
        (&tr.x, "x", BLUE),
        (&tr.x_a, "x_a", RED),
        (&tr.x_b, "x_b", GREEN),
    ] {
        chart
            .draw_series(LineSeries::new(
                tr.t.iter().cloned().zip(ys.iter().cloned()),
                color.stroke_width(2),
            ))?
            .label(name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], color.stroke_width(2)));
    }
    if let Some(ts) = m.settling_time {
        chart
            .draw_series(LineSeries::new(
                [(ts, y_min), (ts, y_max)],
                MAGENTA.stroke_width(1),
            ))?
            .label(format!("settling time {ts:.3} s"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], MAGENTA));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    root.present()?;
    Ok(())
}
