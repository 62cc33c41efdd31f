//! Laser noise (§III-E): how noisy is the laser scan, by the fast noise estimator of Immerkær
//! (1996) applied to an image of the scan. Two images, chosen by the profile (`range_image`):
//!
//! - the **Cartesian image** (the default; what the authors' `snr_estimator.py` computes): each
//!   valid return lit at its position around the robot, and the event is Immerkær's σ of that
//!   image ([`noise_sigma`]);
//! - the **range image** (§III-E as worded: "the laser scanner measurement array is first
//!   rearranged as a square gray scale image"): the ranges in beam order laid row by row, as
//!   grey levels between the sensor's range limits, and the event is the noise variance σ² of
//!   that image ([`range_image_variance`]).
//!
//! docs/vitals.md §5 gives both formulas and the comparison that chose the default.
//!
//! Over 600 lines with its tests: the dense references and the proptests that hold the sparse
//! estimator to them use its private image, so they stay in this file.

use rayon::prelude::*;

use super::{Context, Curve, ParamKind, ParamSpec, Source, Stage, Vital, finite};
use crate::inputs::{Input, Ticks};
use crate::recording::Scan;

/// Laser noise: Immerkær's σ of the scan drawn into an occupancy image, or σ² of the ranges
/// rearranged into a grey image.
pub struct LaserNoise;

/// Immerkær's Laplacian-difference mask: it cancels image structure up to second order and
/// leaves the noise.
pub const MASK: [[i32; 3]; 3] = [[1, -2, 1], [-2, 4, -2], [1, -2, 1]];

/// Grey level of a pixel that a beam's return falls in.
const LIT: i64 = 255;

/// Grey level of a return at `range_max` in the range image (`range_min` is 0): the top of an
/// 8-bit grey scale, as the images Immerkær's estimator was made for. No rounding to whole
/// levels: that would add its own noise (σ² = 1/12) and hide a noise under one level.
pub const RANGE_IMAGE_GREY_MAX: f64 = 255.0;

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
        max: MAX_IMAGE_SIZE_PX as f64,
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
    // The range image is §III-E's wording, and the default since the comparison on simulated
    // ground truth in docs/vitals.md §5 ("Which estimator"); off is the authors' code's image.
    ParamSpec {
        key: "range_image",
        stage: Stage::Signal,
        kind: ParamKind::Flag,
        default: 1.0,
        source: Source::Paper { section: "§III-E", equation: None },
        unit: "",
        help: "on: the ranges in beam order laid row by row into a square grey image (range_min → 0, range_max → 255), event σ² (§III-E as worded); off: the returns drawn around the robot, event σ (the authors' code); a and b differ between the two",
        min: 0.0,
        max: 1.0,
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
        // Not the paper's b = 1, which is for σ² on its own image, whose grey scale it does not
        // give: on this grey scale 1 is about the median σ² of a clean scan. The Cartesian σ
        // takes the authors' b = 1.
        default: 6.914,
        source: Source::Tool {
            reason: "fitted by `fit` on nominal simulated Husky runs for σ² of the range image (docs/vitals.md §5); the paper's b = 1 is for its own image's grey scale, and the Cartesian σ takes it",
        },
        unit: "",
        help: "the event (σ² of the range image; σ of the Cartesian image) at which P = 0.5 (§III-E: 1 on the paper's image; 6.914 fitted for σ², 1 for σ)",
        min: -100.0,
        // σ² of a range image reaches (√(π/2)/6 · 8·255)² ≈ 1.8·10⁵ grey levels², and a short
        // range sensor's nominal σ² can be hundreds.
        max: 200_000.0,
    },
];

/// Largest image side the Cartesian estimator draws, pixels: the bound of `image_size_px`. It
/// bounds the estimator's memory whatever the profile and the scan: one bit a pixel (12.5 MB at
/// this side) and one `u32` a lit pixel (at most one a beam).
pub const MAX_IMAGE_SIZE_PX: usize = 10_000;

/// The pixel, `row · size + col`, that beam `i`'s return lights, when it is valid (finite and in
/// [range_min, range_max]) and falls inside the image.
fn lit_pixel(scan: &Scan, i: usize, r: f32, size: usize, px_per_m: f64) -> Option<u32> {
    let centre = size as f64 / 2.0;
    let limit = size as f64;
    let (rmin, rmax) = (scan.range_min as f64, scan.range_max as f64);
    let r = r as f64;
    if !r.is_finite() || r < rmin || r > rmax {
        return None;
    }
    let theta = scan.angle_min as f64 + i as f64 * scan.angle_increment as f64;
    let x = centre - px_per_m * r * theta.sin();
    let y = centre - px_per_m * r * theta.cos();
    (x > 0.0 && x < limit && y > 0.0 && y < limit)
        .then(|| (y.floor() as usize * size + x.floor() as usize) as u32)
}

/// The pixels a scan lights, in beam order; a pixel two beams light comes twice.
fn lit_pixels(scan: &Scan, size: usize, px_per_m: f64) -> impl Iterator<Item = u32> + '_ {
    scan.ranges.iter().enumerate().filter_map(move |(i, &r)| lit_pixel(scan, i, r, size, px_per_m))
}

fn normaliser(size: usize) -> f64 {
    let inner = size.saturating_sub(2).max(1) as f64;
    (std::f64::consts::PI / 2.0).sqrt() / (6.0 * inner * inner)
}

/// Σ (N ∗ row) over a row of the mask for the 3-bit pattern of lit pixels it covers (bit k: the
/// k-th column): the outer rows of [`MASK`] and its middle row. The mask is symmetric, so the
/// order of the columns does not matter.
const OUTER_ROW: [i64; 8] = row_sums([1, -2, 1]);
const MIDDLE_ROW: [i64; 8] = row_sums([-2, 4, -2]);

const fn row_sums(w: [i64; 3]) -> [i64; 8] {
    let mut out = [0; 8];
    let mut pattern = 0;
    while pattern < 8 {
        let mut k = 0;
        while k < 3 {
            if pattern & (1 << k) != 0 {
                out[pattern] += w[k];
            }
            k += 1;
        }
        pattern += 1;
    }
    out
}

/// One scan drawn into the Cartesian image: a bitmap of its lit pixels and the list of them.
/// Kept per thread and cleared through the list, so that a scan costs O(beams), not O(pixels),
/// and no memory is allocated per scan once the buffers have grown.
#[derive(Default)]
struct LitImage {
    size: usize,
    bits: Vec<u64>,
    lit: Vec<u32>,
}

/// What the list keeps between scans, entries: a hostile scan's list is not kept for the rest
/// of the thread's life.
const KEPT_LIT_CAPACITY: usize = 1 << 16;

impl LitImage {
    /// Draws `scan` into a `size`×`size` image (`size` ≤ [`MAX_IMAGE_SIZE_PX`]), each lit
    /// pixel once.
    fn draw(&mut self, scan: &Scan, size: usize, px_per_m: f64) {
        // The last scan's bits are cleared here rather than after it, so that the bitmap is
        // clean even if that scan's pass was unwound half way.
        if self.size == size {
            for &p in &self.lit {
                self.bits[p as usize / 64] &= !(1 << (p % 64));
            }
        } else {
            self.bits = vec![0; (size * size).div_ceil(64)];
            self.size = size;
        }
        self.lit.clear();
        self.lit.shrink_to(KEPT_LIT_CAPACITY);
        for p in lit_pixels(scan, size, px_per_m) {
            let (word, bit) = (p as usize / 64, 1u64 << (p % 64));
            if self.bits[word] & bit == 0 {
                self.lit.push(p);
                self.bits[word] |= bit;
            }
        }
    }

    /// The lit pixels of columns `col − 2 ..= col + 2` of `row`, bit j for column `col − 2 + j`;
    /// 0 outside the image. One or two words of the bitmap, not five lookups.
    fn row_of_five(&self, row: isize, col: isize) -> usize {
        let size = self.size as isize;
        if row < 0 || row >= size {
            return 0;
        }
        // Column col − 2's index; below 0 only in the first row's first two columns.
        let first = row * size + col - 2;
        let bits = if first >= 0 {
            let (word, shift) = ((first / 64) as usize, (first % 64) as u32);
            let low = self.bits[word] >> shift;
            let high = if shift > 59 { self.bits.get(word + 1).map_or(0, |w| w << (64 - shift)) } else { 0 };
            low | high
        } else {
            self.bits[0] << -first
        };
        // The bits of columns before 0 or from `size` on are pixels of the rows beside it.
        let from = (2 - col).clamp(0, 5);
        let to = (size - col + 2).clamp(0, 5);
        (bits as usize) & ((1 << to) - 1) & !((1 << from) - 1)
    }

    /// Σ |I ∗ N| over the full convolution, in units of one lit pixel's grey level.
    ///
    /// Each lit pixel p = (r, c) reaches the 3×3 block of outputs (r + a, c + b), a, b ∈ 0..3; an
    /// output is counted once, by the first lit pixel of its window in raster order, and from
    /// the bitmap, so every output next to a lit pixel is summed exactly once and no other
    /// output is non-zero. The sum is of integers, so its order cannot change it.
    fn abs_convolution_sum(&self) -> i64 {
        let size = self.size;
        let mut total: i64 = 0;
        for &p in &self.lit {
            let (r, c) = ((p as usize / size) as isize, (p as usize % size) as isize);
            // The 5×5 neighbourhood around p that the nine windows cover; bit j of row i is
            // pixel (r − 2 + i, c − 2 + j), so p is bit 2 of row 2.
            let near: [usize; 5] = std::array::from_fn(|i| self.row_of_five(r - 2 + i as isize, c));
            for a in 0..3 {
                for b in 0..3 {
                    // The window of output (r + a, c + b): rows a..a + 3, columns b..b + 3 of
                    // `near`, p at its row 2 − a, column 2 − b.
                    let window = |i: usize| (near[i] >> b) & 7;
                    let earlier_row = (a..2).any(|i| window(i) != 0);
                    let earlier_in_row = window(2) & ((1 << (2 - b)) - 1) != 0;
                    if earlier_row || earlier_in_row {
                        continue;
                    }
                    let response =
                        OUTER_ROW[window(a)] + MIDDLE_ROW[window(a + 1)] + OUTER_ROW[window(a + 2)];
                    total += response.abs();
                }
            }
        }
        total
    }
}

thread_local! {
    static LIT_IMAGE: std::cell::RefCell<LitImage> = std::cell::RefCell::default();
}

/// Immerkær's σ of `scan` drawn into a `size`×`size` image at `px_per_m`:
/// σ = √(π/2) / (6·(W−2)·(H−2)) · Σ |I ∗ N| over the full convolution.
///
/// Equal to [`noise_sigma_dense`] to the bit, but it reads only the outputs next to a lit pixel
/// (at most nine per beam, from a bitmap of the lit pixels) instead of the whole image: the
/// image is zero elsewhere, and so is the convolution. `size` is capped at
/// [`MAX_IMAGE_SIZE_PX`], as the profile's `image_size_px` is.
pub fn noise_sigma(scan: &Scan, size: usize, px_per_m: f64) -> f64 {
    let size = size.min(MAX_IMAGE_SIZE_PX);
    LIT_IMAGE.with_borrow_mut(|image| {
        image.draw(scan, size, px_per_m);
        normaliser(size) * (image.abs_convolution_sum() * LIT) as f64
    })
}

/// The same σ by the dense full 2-D convolution over every pixel: the reference that
/// [`noise_sigma`] is tested against (it allocates the whole image).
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

/// The range image's side and rows for `beams` beams: side S = ⌈√beams⌉, rows ⌈beams / S⌉ (the
/// last row holds what is left, so every beam is in the image and no pixel is made up).
pub fn range_image_shape(beams: usize) -> (usize, usize) {
    let root = beams.isqrt();
    let side = if root * root < beams { root + 1 } else { root };
    (side, if side == 0 { 0 } else { beams.div_ceil(side) })
}

/// §III-E as worded: σ² of the scan's ranges rearranged into a grey image, by Immerkær's
/// estimator.
///
/// The ranges, in beam order, are laid row by row into an image of [`range_image_shape`], each
/// valid return r (finite, range_min ≤ r ≤ range_max) as the grey level
/// g = 255·(r − range_min)/(range_max − range_min). The mask `MASK` is applied wherever its
/// 3×3 window lies wholly on valid returns (the interior of the image, as Immerkær's estimator
/// is: no border is made up), and
///
///   σ = √(π/2) / (6·n) · Σ |I ∗ N| over those n windows,   returned as σ².
///
/// For a square beam count with every return valid, n = (S − 2)², Immerkær's normaliser. An
/// invalid return (no echo, NaN, out of range) leaves the nine windows that hold it out rather
/// than being given a value: any value would differ from its neighbours and be read as noise.
/// `None` when no window is left (fewer than 3 rows, every window holding an invalid return) or
/// the range limits give no grey scale (not finite, or range_min ≥ range_max).
pub fn range_image_variance(scan: &Scan) -> Option<f64> {
    let scale = GreyScale::of(scan)?;
    let ranges = &scan.ranges;
    let (side, rows) = range_image_shape(ranges.len());
    let grey = |r: f32| scale.grey(r).unwrap_or(f64::NAN);
    GREYS.with_borrow_mut(|greys| {
        // Each beam's grey once, where every window it is in read it again (nine times), for
        // three rows at a time (O(√beams) memory, whatever the scan); NaN marks an invalid
        // return or a pixel past the last beam. A valid grey is finite (0 ..= 255), so a
        // window's response is NaN exactly when it holds an invalid return, and otherwise the
        // same sum, in the same order, as the window read beam by beam
        // (`range_image_variance_by_window` in the tests holds it to that, to the bit).
        greys.clear();
        greys.shrink_to(KEPT_GREYS);
        greys.resize(3 * side, f64::NAN);
        let fill = |greys: &mut [f64], row: usize| {
            let slot = &mut greys[(row % 3) * side..][..side];
            let beams = ranges.get(row * side..).unwrap_or_default();
            for (c, g) in slot.iter_mut().enumerate() {
                *g = beams.get(c).map_or(f64::NAN, |&r| grey(r));
            }
        };
        let mut total = 0.0;
        let mut windows = 0usize;
        if rows >= 3 {
            fill(greys, 0);
            fill(greys, 1);
        }
        for i in 1..rows.saturating_sub(1) {
            fill(greys, i + 1);
            // The window's last pixel lies past the last beam from this column on: `last` is
            // the first column whose window does not fit.
            let last = ranges.len().saturating_sub((i + 1) * side + 1).min(side.saturating_sub(1));
            for j in 1..last {
                let mut response = 0.0;
                for (a, mask_row) in MASK.iter().enumerate() {
                    let row = &greys[((i + a - 1) % 3) * side + j - 1..][..3];
                    for (&m, &g) in mask_row.iter().zip(row) {
                        response += m as f64 * g;
                    }
                }
                if !response.is_nan() {
                    total += f64::abs(response);
                    windows += 1;
                }
            }
        }
        (windows > 0).then(|| {
            let sigma = (std::f64::consts::PI / 2.0).sqrt() / (6.0 * windows as f64) * total;
            sigma * sigma
        })
    })
}

/// The range image's grey scale: a valid return r (finite, range_min ≤ r ≤ range_max) is the
/// grey level 255·(r − range_min)/(range_max − range_min).
#[derive(Clone, Copy)]
struct GreyScale {
    range_min: f64,
    range_max: f64,
    per_m: f64,
}

impl GreyScale {
    /// The scan's scale; `None` where its limits give none (not finite, or range_min ≥
    /// range_max).
    fn of(scan: &Scan) -> Option<Self> {
        let (range_min, range_max) = (scan.range_min as f64, scan.range_max as f64);
        (range_min.is_finite() && range_max.is_finite() && range_min < range_max).then(|| Self {
            range_min,
            range_max,
            per_m: RANGE_IMAGE_GREY_MAX / (range_max - range_min),
        })
    }

    /// The grey level of range `r`, `None` for an invalid return.
    fn grey(self, r: f32) -> Option<f64> {
        let r = r as f64;
        (r.is_finite() && r >= self.range_min && r <= self.range_max)
            .then_some((r - self.range_min) * self.per_m)
    }
}

/// What the grey rows keep between scans, entries: a hostile scan's are not kept for the rest of
/// the thread's life.
const KEPT_GREYS: usize = 1 << 16;

thread_local! {
    static GREYS: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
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

    fn signal_from(&self, ctx: &Context<'_>, ticks: &Ticks, from: usize) -> Vec<Option<f64>> {
        let size = ctx.param("image_size_px").clamp(3.0, MAX_IMAGE_SIZE_PX as f64) as usize;
        let scale = ctx.param("px_per_m");
        let range_image = ctx.flag("range_image");
        let held = ticks.scan.get(from..).unwrap_or_default();
        // Each distinct scan once; ticks that hold the same scan share its value. The ticks hold
        // the scans in order, so those from `from` on are the scans from the first one they hold.
        let first = held.iter().flatten().next().map_or(ticks.scans.len(), |i| *i as usize);
        let scans = ticks.scans.get(first..).unwrap_or_default();
        let noise: Vec<Option<f64>> = scans
            .par_iter()
            .map(|s| if range_image { range_image_variance(s) } else { Some(noise_sigma(s, size, scale)) })
            .collect();
        held.iter()
            .map(|i| {
                i.and_then(|i| {
                    noise.get((i as usize).checked_sub(first)?).copied().flatten().and_then(finite)
                })
            })
            .collect()
    }

    fn event_from(
        &self,
        _ctx: &Context<'_>,
        signal: &[Option<f64>],
        earlier: &[Option<f64>],
    ) -> Vec<Option<f64>> {
        super::event_is_signal(signal, earlier)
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

    /// The sparse estimator as it was before issue 25: the lit pixels sorted and deduplicated,
    /// then nine contributions per lit pixel sorted by output pixel and summed per run. The new
    /// form must give its value to the bit.
    fn noise_sigma_sorted(scan: &Scan, size: usize, px_per_m: f64) -> f64 {
        let mut lit: Vec<u32> = lit_pixels(scan, size, px_per_m).collect();
        lit.sort_unstable();
        lit.dedup();
        let out_w = size + 2;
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

    /// Σ |I ∗ N| in units of one lit pixel's grey, for the lit pixels `(row, col)` of a 10×10
    /// image.
    fn units(pixels: &[(u32, u32)]) -> i64 {
        let mut image = LitImage { size: 10, bits: vec![0; 2], lit: Vec::new() };
        for &(row, col) in pixels {
            let p = row * 10 + col;
            image.bits[p as usize / 64] |= 1 << (p % 64);
            image.lit.push(p);
        }
        image.abs_convolution_sum()
    }

    #[test]
    fn a_run_along_an_axis_costs_one_pixel_and_a_diagonal_run_each_pixel() {
        // By hand: one pixel gives Σ|N| = 16. Three in a row give, per outer mask row, the
        // shifted sum [1, −1, 0, −1, 1] (4) and in the middle row [−2, 2, 0, 2, −2] (8): 16 again,
        // the interior cancels. Three on a diagonal give the rows [1, −2, 1, 0, 0],
        // [−2, 5, −4, 1, 0], [1, −4, 6, −4, 1], [0, 1, −4, 5, −2], [0, 0, 1, −2, 1]: 48, as
        // three isolated pixels. At the image's corner the full convolution still sees all 16.
        assert_eq!(units(&[(4, 4)]), 16);
        assert_eq!(units(&[(4, 4), (4, 5), (4, 6)]), 16);
        assert_eq!(units(&[(3, 4), (4, 4), (5, 4)]), 16);
        assert_eq!(units(&[(3, 3), (4, 4), (5, 5)]), 48);
        assert_eq!(units(&[(2, 2), (2, 6), (7, 3)]), 48);
        assert_eq!(units(&[(0, 0)]), 16);
        assert_eq!(units(&[(9, 9), (0, 9)]), 32);
    }

    #[test]
    fn a_pixel_that_many_beams_light_is_kept_once() {
        // 200 000 beams on a 40×40 image: at most 1600 lit pixels, each kept once.
        let ranges: Vec<f32> = (0..200_000).map(|i| 0.05 + (i % 997) as f32 * 0.0005).collect();
        let s = Scan {
            angle_min: -3.1,
            angle_increment: 6.2 / 200_000.0,
            range_min: 0.05,
            range_max: 20.0,
            ranges,
        };
        let sparse = noise_sigma(&s, 40, 40.0);
        assert_eq!(sparse.to_bits(), noise_sigma_dense(&s, 40, 40.0).to_bits());
        LIT_IMAGE.with_borrow(|image| assert!(image.lit.len() <= 1600, "{}", image.lit.len()));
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
            prop_assert_eq!(sparse.to_bits(), dense.to_bits(), "{} vs {}", sparse, dense);
        }

        #[test]
        fn the_sort_free_estimator_equals_the_sorted_one_to_the_bit(
            ranges in proptest::collection::vec(prop_oneof![0.0f32..30.0, Just(f32::INFINITY), Just(f32::NAN), Just(-1.0f32)], 0..2000),
            size in 0usize..400,
            scale in 0.5f64..200.0,
            angle_min in -4.0f32..4.0,
            increment in -0.05f32..0.05,
        ) {
            let s = Scan { angle_min, angle_increment: increment, range_min: 0.05, range_max: 25.0, ranges };
            // Twice, with another size in between: the per-thread bitmap must come back clean.
            let first = noise_sigma(&s, size, scale);
            let _ = noise_sigma(&s, size / 2 + 3, scale * 1.5);
            let second = noise_sigma(&s, size, scale);
            let sorted = noise_sigma_sorted(&s, size, scale);
            prop_assert_eq!(first.to_bits(), sorted.to_bits(), "{} vs {}", first, sorted);
            prop_assert_eq!(second.to_bits(), sorted.to_bits());
        }

        #[test]
        fn any_lit_pattern_sums_as_the_dense_full_convolution(
            size in 1usize..24,
            seed in proptest::collection::vec(any::<bool>(), 24 * 24),
        ) {
            // Small, dense images: every border case of the bitmap's rows of five (first and
            // last rows and columns, words that straddle a row's end) is hit.
            let lit: Vec<u32> = (0..size * size).filter(|p| seed[*p]).map(|p| p as u32).collect();
            let mut image = LitImage { size, bits: vec![0; (size * size).div_ceil(64)], lit: Vec::new() };
            for &p in &lit {
                image.bits[p as usize / 64] |= 1 << (p % 64);
                image.lit.push(p);
            }
            let on = |r: isize, c: isize| {
                r >= 0 && c >= 0 && (r as usize) < size && (c as usize) < size && seed[r as usize * size + c as usize]
            };
            let mut dense = 0i64;
            for i in 0..size as isize + 2 {
                for j in 0..size as isize + 2 {
                    let mut acc = 0;
                    for (a, row) in MASK.iter().enumerate() {
                        for (b, &m) in row.iter().enumerate() {
                            if on(i - a as isize, j - b as isize) {
                                acc += m as i64;
                            }
                        }
                    }
                    dense += acc.abs();
                }
            }
            prop_assert_eq!(image.abs_convolution_sum(), dense);
        }

        #[test]
        fn the_range_image_variance_equals_the_grid_computation(
            ranges in proptest::collection::vec(
                prop_oneof![8 => 0.0f32..30.0, 1 => Just(f32::INFINITY), 1 => Just(f32::NAN), 1 => Just(-2.0f32)],
                0..700,
            ),
            range_min in 0.0f32..1.0,
            range_max in 5.0f32..40.0,
        ) {
            let s = Scan { angle_min: 0.0, angle_increment: 0.01, range_min, range_max, ranges };
            let fast = range_image_variance(&s);
            let dense = range_image_variance_dense(&s);
            prop_assert_eq!(fast.is_some(), dense.is_some());
            if let (Some(f), Some(d)) = (fast, dense) {
                prop_assert!((f - d).abs() <= 1e-12 * d.max(1.0), "{} vs {}", f, d);
            }
            prop_assert_eq!(fast.map(f64::to_bits), range_image_variance_by_window(&s).map(f64::to_bits));
        }
    }

    /// The range image's σ² as it was computed before issue 25's last change: each window read
    /// beam by beam, a beam's grey computed in every window that holds it. The form kept must
    /// give its value to the bit.
    fn range_image_variance_by_window(scan: &Scan) -> Option<f64> {
        let scale = GreyScale::of(scan)?;
        let ranges = &scan.ranges;
        let (side, rows) = range_image_shape(ranges.len());
        let grey = |k: usize| scale.grey(ranges[k]);
        let mut total = 0.0;
        let mut windows = 0usize;
        for i in 1..rows.saturating_sub(1) {
            for j in 1..side.saturating_sub(1) {
                // The window's last pixel lies past the last beam, and so do those of the rest of
                // this row's windows.
                if (i + 1) * side + j + 1 >= ranges.len() {
                    break;
                }
                let response = (0..3).try_fold(0.0, |acc, a| {
                    (0..3).try_fold(acc, |acc, b| {
                        Some(acc + MASK[a][b] as f64 * grey((i + a - 1) * side + j + b - 1)?)
                    })
                });
                if let Some(response) = response {
                    total += f64::abs(response);
                    windows += 1;
                }
            }
        }
        (windows > 0).then(|| {
            let sigma = (std::f64::consts::PI / 2.0).sqrt() / (6.0 * windows as f64) * total;
            sigma * sigma
        })
    }

    /// The range image's σ² computed the long way: the image built as a grid (a pixel past the
    /// last beam or on an invalid return is None), the mask applied at every interior pixel
    /// whose window is all Some, Immerkær's sum divided by the windows counted.
    fn range_image_variance_dense(scan: &Scan) -> Option<f64> {
        let n = scan.ranges.len();
        let side = (1..=n).find(|s| s * s >= n)?;
        let rows = n.div_ceil(side);
        let (lo, hi) = (scan.range_min as f64, scan.range_max as f64);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return None;
        }
        let mut image = vec![vec![None; side]; rows];
        for (k, &r) in scan.ranges.iter().enumerate() {
            let r = r as f64;
            if r.is_finite() && (lo..=hi).contains(&r) {
                image[k / side][k % side] = Some(255.0 * (r - lo) / (hi - lo));
            }
        }
        let (mut sum, mut count) = (0.0, 0);
        for i in 1..rows.saturating_sub(1) {
            for j in 1..side.saturating_sub(1) {
                let mut acc = Some(0.0);
                for (a, mask_row) in MASK.iter().enumerate() {
                    for (b, &m) in mask_row.iter().enumerate() {
                        acc = acc.zip(image[i + a - 1][j + b - 1]).map(|(acc, g)| acc + m as f64 * g);
                    }
                }
                if let Some(acc) = acc {
                    sum += acc.abs();
                    count += 1;
                }
            }
        }
        (count > 0).then(|| ((std::f64::consts::PI / 2.0).sqrt() * sum / (6.0 * count as f64)).powi(2))
    }

    /// A scan of `ranges` on a sensor whose limits are 0 and 255 m, so a range is its grey.
    fn grey_scan(ranges: Vec<f32>) -> Scan {
        Scan { angle_min: 0.0, angle_increment: 0.01, range_min: 0.0, range_max: 255.0, ranges }
    }

    #[test]
    fn the_range_image_is_the_smallest_square_that_holds_the_beams() {
        assert_eq!(range_image_shape(0), (0, 0));
        assert_eq!(range_image_shape(9), (3, 3));
        assert_eq!(range_image_shape(10), (4, 3));
        assert_eq!(range_image_shape(541), (24, 23));
        assert_eq!(range_image_shape(360), (19, 19));
        assert_eq!(range_image_shape(10_000_000), (3163, 3162));
    }

    #[test]
    fn one_spike_in_a_flat_three_by_three_image_gives_two_pi() {
        // One window; its response is 4·3 = 12 grey levels, so σ = √(π/2)·12/6 and σ² = 2π.
        let mut ranges = vec![10.0; 9];
        ranges[4] = 13.0;
        let v = range_image_variance(&grey_scan(ranges)).expect("one window");
        assert!((v - 2.0 * std::f64::consts::PI).abs() < 1e-12, "{v}");
        // The grey scale follows the range limits: on a 0.5–4.5 m sensor a grey level is
        // 4/255 m, so a spike of 1/16 m is 255/64 levels.
        let mut ranges = vec![2.0; 9];
        ranges[4] = 2.0625;
        let s = Scan { range_min: 0.5, range_max: 4.5, ..grey_scan(ranges) };
        let v = range_image_variance(&s).expect("one window");
        let expected = std::f64::consts::FRAC_PI_2 * (4.0 * 255.0 / 64.0 / 6.0f64).powi(2);
        assert!((v - expected).abs() < 1e-12, "{v} vs {expected}");
    }

    #[test]
    fn a_ramp_of_ranges_has_no_noise() {
        // Ranges linear in the beam index are a plane in the image (row i, column j: k = i·S + j),
        // which the mask cancels, whatever S.
        let ranges: Vec<f32> = (0..541).map(|k| 1.0 + 0.25 * k as f32).collect();
        let v = range_image_variance(&grey_scan(ranges)).expect("windows");
        assert!(v.abs() < 1e-18, "{v}");
    }

    #[test]
    fn white_noise_on_a_flat_image_is_estimated_as_its_variance() {
        // Immerkær's estimator is unbiased for Gaussian noise on a flat image: 100×100 beams at
        // 100 grey with σ = 2 grey give σ² ≈ 4 (its standard error here is about 1 %).
        use rand::{Rng as _, SeedableRng as _};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let ranges: Vec<f32> = (0..10_000)
            .map(|_| (100.0 + 2.0 * rng.sample::<f64, _>(rand_distr::StandardNormal)) as f32)
            .collect();
        let v = range_image_variance(&grey_scan(ranges)).expect("windows");
        assert!((v - 4.0).abs() < 0.2, "{v}");
    }

    #[test]
    fn invalid_returns_and_missing_pixels_leave_their_windows_out() {
        // 10 beams: 4 per row, 3 rows; the only window would reach beam 10, past the last.
        assert_eq!(range_image_variance(&grey_scan(vec![5.0; 10])), None);
        // 11 beams: that window exists (beams 0–2, 4–6, 8–10), the next would reach beam 11.
        let mut ranges = vec![5.0; 11];
        ranges[5] = 8.0;
        let v = range_image_variance(&grey_scan(ranges)).expect("one window");
        assert!((v - 2.0 * std::f64::consts::PI).abs() < 1e-12, "{v}");
        // 5×5 with a spike at (1, 1) (response 12 in window (1, 1), 6 in the windows beside it,
        // 3 on the diagonal): all nine windows, or eight without the one holding a corner NaN.
        let mut ranges = vec![10.0; 25];
        ranges[6] = 13.0;
        let both = |ranges: Vec<f32>| range_image_variance(&grey_scan(ranges)).expect("windows");
        let expected = |sum: f64, n: f64| ((std::f64::consts::PI / 2.0).sqrt() * sum / (6.0 * n)).powi(2);
        assert!((both(ranges.clone()) - expected(12.0 + 6.0 + 6.0 + 3.0, 9.0)).abs() < 1e-12);
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0, 300.0] {
            let mut r = ranges.clone();
            r[0] = bad;
            assert!((both(r) - expected(6.0 + 6.0 + 3.0, 8.0)).abs() < 1e-12, "{bad}");
        }
        // Every window holds the centre of a 5×5 or a 3×3 image.
        let mut r = vec![10.0; 25];
        r[12] = f32::NAN;
        assert_eq!(range_image_variance(&grey_scan(r)), None);
        let mut r = vec![10.0; 9];
        r[4] = f32::NAN;
        assert_eq!(range_image_variance(&grey_scan(r)), None);
        // No grey scale without finite, ordered limits.
        for (lo, hi) in [(1.0, 1.0), (2.0, 1.0), (0.0, f32::INFINITY), (f32::NAN, 1.0)] {
            let s = Scan { range_min: lo, range_max: hi, ..grey_scan(vec![0.5; 25]) };
            assert_eq!(range_image_variance(&s), None, "{lo} {hi}");
        }
    }

    #[test]
    fn the_vital_reads_the_estimator_its_profile_chooses() {
        use crate::inputs::Ticks;
        use crate::profile::Profile;
        let varied_scan = |k: usize| {
            let ranges: Vec<f32> = (0..541).map(|i| 2.0 + ((i * 7919 + k * 31) % 97) as f32 / 50.0).collect();
            scan(ranges)
        };
        let mut ticks = Ticks { dt_s: 1.0, ..Default::default() };
        for k in 0..6 {
            ticks.scans.push(varied_scan(k));
        }
        ticks.scan = vec![None, Some(0), Some(1), Some(1), Some(2), Some(3), Some(4), Some(5)];
        ticks.ekf = vec![None; 8];
        // The husky profile takes the default, the range image.
        let mut profile = Profile::built_in("husky").expect("husky");
        let ctx = profile.context(&LaserNoise, 1.0);
        let image = LaserNoise.signal(&ctx, &ticks);
        let expected: Vec<Option<f64>> = ticks
            .scan
            .iter()
            .map(|i| i.and_then(|i| range_image_variance(&ticks.scans[i as usize])))
            .collect();
        assert_eq!(image, expected);
        // Grown tick by tick, it gives the same values as the whole series.
        for from in 0..8 {
            assert_eq!(LaserNoise.signal_from(&ctx, &ticks, from), image[from..].to_vec());
        }
        profile.set_param(&LaserNoise, "range_image", 0.0);
        let ctx = profile.context(&LaserNoise, 1.0);
        let cartesian = LaserNoise.signal(&ctx, &ticks);
        assert_eq!(cartesian[0], None);
        assert_eq!(cartesian[3], Some(noise_sigma(&ticks.scans[1], 600, 40.0)));
        assert!(image[1].is_some_and(|v| v > 0.0) && image[1] != cartesian[1]);
        for from in 0..8 {
            assert_eq!(LaserNoise.signal_from(&ctx, &ticks, from), cartesian[from..].to_vec());
        }
    }

    #[test]
    fn sparse_equals_dense_at_the_papers_image_size() {
        let ranges: Vec<f32> = (0..541).map(|i| 2.0 + ((i * 7919) % 97) as f32 / 50.0).collect();
        let s = scan(ranges);
        assert_eq!(noise_sigma(&s, 600, 40.0).to_bits(), noise_sigma_dense(&s, 600, 40.0).to_bits());
    }
}
