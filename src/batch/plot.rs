//! The PNG of a batch (`batch --plot`): average health against T_comp, one colour per label,
//! and per label a box plot of the average health and one of T_comp. Drawn with plotters'
//! bitmap backend and the font shipped in `assets/fonts`, so that no system font library is
//! needed.

use std::path::Path;

use super::{BatchError, ExperimentStats, LabelStats, Row};
use crate::stats::FiveNumbers;

/// The font the plot's text is drawn in: Hack (MIT and Bitstream Vera licences, see
/// `assets/fonts/Hack-LICENSE.txt`), shipped in the repository so that no system font library
/// is needed.
const FONT: &[u8] = include_bytes!("../../assets/fonts/Hack-Regular.ttf");

/// The shipped font could not be registered with plotters (it is not a font file it can read).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the shipped font could not be loaded")]
pub struct FontError;

/// Registers [`FONT`] as plotters' `sans-serif`, once per process.
fn register_font() -> Result<(), FontError> {
    static ONCE: std::sync::OnceLock<Result<(), FontError>> = std::sync::OnceLock::new();
    *ONCE.get_or_init(|| {
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
            .map_err(|_| FontError)
    })
}

/// Draws the experiment as a PNG at `path`: average health against T_comp, one colour per
/// label, and box plots per label of the average health and of T_comp.
#[allow(
    clippy::too_many_lines,
    reason = "one figure drawn panel by panel: the plotting library's builder calls in order, nothing to split"
)]
pub fn plot(rows: &[Row], stats: &ExperimentStats, path: &Path) -> Result<(), BatchError> {
    use plotters::prelude::*;
    register_font().map_err(|source| BatchError::Font { path: path.to_owned(), source })?;
    let e = |e: &dyn std::fmt::Display| BatchError::Plot { path: path.to_owned(), reason: e.to_string() };

    let labels: Vec<&str> = stats.labels.iter().map(|l| l.label.as_str()).collect();
    let colour =
        |label: &str| Palette99::pick(labels.iter().position(|l| *l == label).unwrap_or(0)).to_rgba();
    let display = |l: &str| if l.is_empty() { "(none)".to_owned() } else { l.to_owned() };

    // Drawn under a temporary name (with the extension, which picks the encoder), then renamed.
    let target = crate::output::AtomicWrite::keeping_extension(path);
    let temp = target.temp().to_owned();
    let root = BitMapBackend::new(&temp, (1500, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (title, body) = root.split_vertically(40);
    let rho = match &stats.spearman {
        Some(s) => {
            format!("Spearman ρ(average health, T_comp) = {:.3}, p = {:.2e}, n = {}", s.rho, s.p_value, s.n)
        }
        None => format!("Spearman ρ undefined ({} reached runs)", stats.reached_runs),
    };
    title.draw(&Text::new(rho, (20, 10), ("sans-serif", 20).into_font().color(&BLACK))).map_err(|x| e(&x))?;
    let panels = body.split_evenly((1, 3));

    // The ranges, padded so that no point sits on the frame.
    let pad = |lo: f64, hi: f64| {
        if !(lo.is_finite() && hi.is_finite()) {
            return (0.0, 1.0);
        }
        let span = (hi - lo).abs().max(1e-6);
        (lo - 0.08 * span, hi + 0.08 * span)
    };
    let pairs: Vec<(&Row, f64, f64)> =
        rows.iter().filter(|r| r.reached).filter_map(|r| Some((r, r.t_comp_s?, r.average_health?))).collect();
    let health_all: Vec<f64> =
        rows.iter().filter_map(|r| r.average_health).filter(|v| v.is_finite()).collect();
    let t_all: Vec<f64> = pairs.iter().map(|p| p.1).collect();
    let (h0, h1) = pad(
        health_all.iter().copied().fold(f64::INFINITY, f64::min),
        health_all.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (t0, t1) = pad(
        t_all.iter().copied().fold(f64::INFINITY, f64::min),
        t_all.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );

    {
        let mut chart = ChartBuilder::on(&panels[0])
            .caption("average health vs T_comp (reached runs)", ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, h0..h1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("T_comp (s)")
            .y_desc("average health")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|x| e(&x))?;
        for label in &labels {
            let c = colour(label);
            let pts: Vec<(f64, f64)> =
                pairs.iter().filter(|p| p.0.label == *label).map(|p| (p.1, p.2)).collect();
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 5, c.filled())))
                .map_err(|x| e(&x))?
                .label(display(label))
                .legend(move |(x, y)| Circle::new((x, y), 5, c.filled()));
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|x| e(&x))?;
    }

    // Boxes drawn by hand rather than with plotters' `Boxplot`, whose whiskers go to the
    // 1.5·IQR fences even where no run lies: here they end at the extreme runs, with every run
    // drawn as a dot over its box.
    let n = labels.len().max(1);
    let boxes = |area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
                 caption: &str,
                 y_desc: &str,
                 lo: f64,
                 hi: f64,
                 pick: &dyn Fn(&LabelStats) -> Vec<f64>|
     -> Result<(), BatchError> {
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)
            .map_err(|x| e(&x))?;
        let names: Vec<String> = labels.iter().map(|l| display(l)).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .y_desc(y_desc)
            .label_style(("sans-serif", 13))
            .x_labels(n)
            .x_label_formatter(&|v| {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .draw()
            .map_err(|x| e(&x))?;
        for (i, l) in stats.labels.iter().enumerate() {
            let values = pick(l);
            let Some(f) = FiveNumbers::of(&values) else { continue };
            let c = colour(&l.label);
            let x = i as f64;
            let w = 0.3;
            let style = c.stroke_width(2);
            chart
                .draw_series([
                    PathElement::new(vec![(x, f.min), (x, f.q1)], style),
                    PathElement::new(vec![(x, f.q3), (x, f.max)], style),
                    PathElement::new(vec![(x - w / 2.0, f.min), (x + w / 2.0, f.min)], style),
                    PathElement::new(vec![(x - w / 2.0, f.max), (x + w / 2.0, f.max)], style),
                    PathElement::new(vec![(x - w, f.median), (x + w, f.median)], c.stroke_width(3)),
                ])
                .map_err(|x| e(&x))?;
            chart
                .draw_series(std::iter::once(Rectangle::new([(x - w, f.q1), (x + w, f.q3)], style)))
                .map_err(|x| e(&x))?;
            chart
                .draw_series(values.iter().map(|v| Circle::new((x, *v), 3, BLACK.mix(0.6).filled())))
                .map_err(|x| e(&x))?;
        }
        Ok(())
    };
    let health_of = |l: &LabelStats| -> Vec<f64> {
        rows.iter()
            .filter(|r| r.label == l.label)
            .filter_map(|r| r.average_health)
            .filter(|v| v.is_finite())
            .collect()
    };
    let t_of = |l: &LabelStats| -> Vec<f64> {
        rows.iter()
            .filter(|r| r.label == l.label && r.reached)
            .filter_map(|r| r.t_comp_s)
            .filter(|v| v.is_finite())
            .collect()
    };
    boxes(&panels[1], "average health per label", "average health", h0, h1, &health_of)?;
    boxes(&panels[2], "T_comp per label (reached runs)", "T_comp (s)", t0, t1, &t_of)?;
    root.present().map_err(|x| e(&x))?;
    target.commit_written().map_err(|source| BatchError::Io { path: path.to_owned(), source })
}
