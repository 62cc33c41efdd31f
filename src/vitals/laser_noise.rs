//! Laser noise σ_noise (§III-E): how noisy is the laser scan, drawn as an image, by the fast noise
//! estimator of Immerkær (1996)?

use rayon::prelude::*;

use super::{Context, Curve, ParamKind, ParamSpec, Source, Stage, Vital, finite};
use crate::inputs::{Input, Ticks};
use crate::recording::Scan;

/// Laser noise: Immerkær's σ of the scan drawn into an occupancy image.
pub struct LaserNoise;

/// Immerkær's Laplacian-difference mask: it cancels image structure up to second order and
/// leaves the noise.
pub const MASK: [[i32; 3]; 3] = [[1, -2, 1], [-2, 4, -2], [1, -2, 1]];

/// Grey level of a pixel that a beam's return falls in.
const LIT: i64 = 255;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "image_size_px",
        stage: Stage::Signal,
        kind: ParamKind::Integer,
        default: 600.0,
        source: Source::AuthorsCode { file: "build/rv_test/catkin_generated/installspace/snr_estimator.py" },
        unit: "px",
        help: "the scan is drawn into a square image of this side, the robot at its centre (§III-E)",
        min: 3.0,
        max: 10000.0,
    },
    ParamSpec {
        key: "px_per_m",
        stage: Stage::Signal,
        kind: ParamKind::Real,
        default: 40.0,
        source: Source::AuthorsCode { file: "build/rv_test/catkin_generated/installspace/snr_estimator.py" },
        unit: "px/m",
        help: "image scale (§III-E); returns beyond the image edge are not drawn",
        min: 0.01,
        max: 10000.0,
    },
    ParamSpec {
        key: "a",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: 5.0,
        source: Source::Paper { section: "§III-E", equation: None },
        unit: "",
        help: "sigmoid steepness (§III-E)",
        min: -100.0,
        max: 100.0,
    },
    ParamSpec {
        key: "b",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: 1.0,
        source: Source::Paper { section: "§III-E", equation: None },
        unit: "",
        help: "σ at which P = 0.5 (§III-E)",
        min: -100.0,
        max: 100.0,
    },
];

/// The pixels a scan lights, as `row · size + col`, sorted and unique.
fn lit_pixels(scan: &Scan, size: usize, px_per_m: f64) -> Vec<u32> {
    let centre = size as f64 / 2.0;
    let limit = size as f64;
    let (rmin, rmax) = (scan.range_min as f64, scan.range_max as f64);
    let mut lit: Vec<u32> = scan
        .ranges
        .iter()
        .enumerate()
        .filter_map(|(i, &r)| {
            let r = r as f64;
            if !r.is_finite() || r < rmin || r > rmax {
                return None;
            }
            let theta = scan.angle_min as f64 + i as f64 * scan.angle_increment as f64;
            let x = centre - px_per_m * r * theta.sin();
            let y = centre - px_per_m * r * theta.cos();
            (x > 0.0 && x < limit && y > 0.0 && y < limit)
                .then(|| (y.floor() as usize * size + x.floor() as usize) as u32)
        })
        .collect();
    lit.sort_unstable();
    lit.dedup();
    lit
}

fn normaliser(size: usize) -> f64 {
    let inner = size.saturating_sub(2).max(1) as f64;
    (std::f64::consts::PI / 2.0).sqrt() / (6.0 * inner * inner)
}

/// Immerkær's σ of `scan` drawn into a `size`×`size` image at `px_per_m`:
/// σ = √(π/2) / (6·(W−2)·(H−2)) · Σ |I ∗ N| over the full convolution.
///
/// Equal to [`noise_sigma_dense`], but it touches only the output pixels next to a lit pixel (at
/// most nine per beam) instead of the whole image: the image is zero elsewhere, and so is the
/// convolution.
pub fn noise_sigma(scan: &Scan, size: usize, px_per_m: f64) -> f64 {
    let lit = lit_pixels(scan, size, px_per_m);
    let out_w = size + 2;
    // Each lit pixel adds N·255 to the 3×3 block of the full output below-right of it; sort the
    // contributions by output pixel and sum each run.
    let mut contributions: Vec<(u32, i64)> = Vec::with_capacity(lit.len() * 9);
    for &p in &lit {
        let (row, col) = (p as usize / size, p as usize % size);
        for (a, mask_row) in MASK.iter().enumerate() {
            for (b, &m) in mask_row.iter().enumerate() {
                contributions.push((((row + a) * out_w + col + b) as u32, m as i64 * LIT));
            }
        }
    }
    contributions.sort_unstable_by_key(|c| c.0);
    let mut total: i64 = 0;
    let mut i = 0;
    while i < contributions.len() {
        let (id, mut sum) = contributions[i];
        i += 1;
        while i < contributions.len() && contributions[i].0 == id {
            sum += contributions[i].1;
            i += 1;
        }
        total += sum.abs();
    }
    normaliser(size) * total as f64
}

/// The same σ by the dense full 2-D convolution over every pixel: the reference that
/// [`noise_sigma`] is tested against.
pub fn noise_sigma_dense(scan: &Scan, size: usize, px_per_m: f64) -> f64 {
    let mut image = vec![0i64; size * size];
    for p in lit_pixels(scan, size, px_per_m) {
        image[p as usize] = LIT;
    }
    let mut total: i64 = 0;
    for i in 0..size + 2 {
        for j in 0..size + 2 {
            let mut acc = 0;
            for (a, mask_row) in MASK.iter().enumerate() {
                for (b, &m) in mask_row.iter().enumerate() {
                    let (r, c) = (i as isize - a as isize, j as isize - b as isize);
                    if r >= 0 && c >= 0 && (r as usize) < size && (c as usize) < size {
                        acc += m as i64 * image[r as usize * size + c as usize];
                    }
                }
            }
            total += acc.abs();
        }
    }
    normaliser(size) * total as f64
}

impl Vital for LaserNoise {
    fn id(&self) -> &'static str {
        "laser_noise"
    }
    fn name(&self) -> &'static str {
        "laser noise σ_noise"
    }
    fn inputs(&self) -> &'static [Input] {
        &[Input::Scan]
    }
    fn params(&self) -> &'static [ParamSpec] {
        PARAMS
    }
    fn curve(&self) -> Curve {
        Curve::Logistic { a: "a", b: "b" }
    }

    fn signal(&self, ctx: &Context<'_>, ticks: &Ticks) -> Vec<Option<f64>> {
        self.signal_from(ctx, ticks, 0)
    }

    fn signal_from(&self, ctx: &Context<'_>, ticks: &Ticks, from: usize) -> Vec<Option<f64>> {
        let size = ctx.param("image_size_px").clamp(3.0, 10_000.0) as usize;
        let scale = ctx.param("px_per_m");
        let held = ticks.scan.get(from..).unwrap_or_default();
        // Each distinct scan once; ticks that hold the same scan share its σ. The ticks hold the
        // scans in order, so those from `from` on are the scans from the first one they hold.
        let first = held.iter().flatten().next().map_or(ticks.scans.len(), |i| *i as usize);
        let scans = ticks.scans.get(first..).unwrap_or_default();
        let sigma: Vec<f64> = scans.par_iter().map(|s| noise_sigma(s, size, scale)).collect();
        held.iter()
            .map(|i| i.and_then(|i| sigma.get((i as usize).checked_sub(first)?).copied().and_then(finite)))
            .collect()
    }

    fn event(&self, _ctx: &Context<'_>, signal: &[Option<f64>]) -> Vec<Option<f64>> {
        signal.to_vec()
    }

    fn event_from(
        &self,
        _ctx: &Context<'_>,
        signal: &[Option<f64>],
        earlier: &[Option<f64>],
    ) -> Vec<Option<f64>> {
        signal.get(earlier.len()..).unwrap_or_default().to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn scan(ranges: Vec<f32>) -> Scan {
        let n = ranges.len().max(1) as f32;
        Scan { angle_min: -2.35, angle_increment: 4.7 / n, range_min: 0.05, range_max: 20.0, ranges }
    }

    #[test]
    fn an_empty_scan_has_no_noise() {
        assert_eq!(noise_sigma(&scan(vec![f32::INFINITY; 10]), 600, 40.0), 0.0);
    }

    #[test]
    fn one_isolated_return_gives_the_masks_weight() {
        // One lit pixel: Σ|N|·255 = 16·255 over the full convolution.
        let s =
            Scan { angle_min: 0.0, angle_increment: 0.1, range_min: 0.0, range_max: 10.0, ranges: vec![2.0] };
        let expected = (std::f64::consts::PI / 2.0).sqrt() / (6.0 * 598.0 * 598.0) * 16.0 * 255.0;
        assert!((noise_sigma(&s, 600, 40.0) - expected).abs() < 1e-15);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn sparse_estimator_equals_the_dense_convolution(
            ranges in proptest::collection::vec(prop_oneof![0.0f32..9.0, Just(f32::INFINITY), Just(f32::NAN)], 0..400),
            size in 20usize..120,
            scale in 2.0f64..60.0,
        ) {
            let s = scan(ranges);
            let sparse = noise_sigma(&s, size, scale);
            let dense = noise_sigma_dense(&s, size, scale);
            prop_assert!((sparse - dense).abs() <= 1e-12 * dense.max(1.0), "{sparse} vs {dense}");
        }
    }

    #[test]
    fn sparse_equals_dense_at_the_papers_image_size() {
        let ranges: Vec<f32> = (0..541).map(|i| 2.0 + ((i * 7919) % 97) as f32 / 50.0).collect();
        let s = scan(ranges);
        assert!((noise_sigma(&s, 600, 40.0) - noise_sigma_dense(&s, 600, 40.0)).abs() < 1e-12);
    }
}
