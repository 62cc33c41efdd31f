//! The few statistics `batch`, `fit` and `evaluate` need: Spearman's rank correlation with its
//! p-value, the Jonckheere–Terpstra test for a trend across ordered groups, and quantiles.
//!
//! Spearman's ρ is Pearson's correlation of the ranks, ties taking the average of the ranks
//! they span (as `scipy.stats.spearmanr` does). Its two-sided p-value, for the null hypothesis
//! that the two are independent, is exact for small samples (every permutation of one sample's
//! ranks is enumerated, so ties are handled exactly too) and otherwise from the t-distribution
//! approximation t = ρ·√((n−2)/(1−ρ²)) with n−2 degrees of freedom, which is what scipy reports
//! for every n. The t distribution is `statrs`'s; the permutation count is here, as no crate
//! offers it.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Largest sample for which [`spearman`] enumerates every permutation (9! = 362 880 of them);
/// beyond it the t approximation is within a few per cent of the exact value anyway.
pub const EXACT_MAX_N: usize = 9;

/// How a p-value was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PValueMethod {
    /// Every permutation of the ranks enumerated.
    Exact,
    /// Student's t with n − 2 degrees of freedom.
    TDistribution,
}

/// Spearman's rank correlation of two samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spearman {
    /// ρ, in [−1, 1].
    pub rho: f64,
    /// Two-sided p-value of ρ under independence.
    pub p_value: f64,
    /// Number of pairs.
    pub n: usize,
    /// How `p_value` was obtained.
    pub method: PValueMethod,
}

/// Ranks from 1, ties taking the mean of the ranks they span. Non-finite values are ranked by
/// [`f64::total_cmp`]; callers filter them out first.
pub fn ranks(x: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut out = vec![0.0; x.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && x[order[j + 1]] == x[order[i]] {
            j += 1;
        }
        // Positions i..=j (0-based) hold ranks i+1..=j+1; their mean is (i + j)/2 + 1.
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            out[k] = rank;
        }
        i = j + 1;
    }
    out
}

/// Pearson's correlation; `None` when the samples differ in length, have fewer than two
/// pairs, or one of them is constant.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return None;
    }
    Some((sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0))
}

/// Spearman's ρ of the pairs (x_i, y_i) and its two-sided p-value: exact up to
/// [`EXACT_MAX_N`] pairs, the t approximation above. `None` when there are fewer than three
/// pairs, a value is not finite, or either sample is constant (ρ is undefined).
pub fn spearman(x: &[f64], y: &[f64]) -> Option<Spearman> {
    let method = if x.len() <= EXACT_MAX_N { PValueMethod::Exact } else { PValueMethod::TDistribution };
    spearman_with(x, y, method)
}

/// [`spearman`] with the p-value's method chosen by the caller. [`PValueMethod::Exact`] is
/// refused (`None`) above 10 pairs, where it would take too long.
pub fn spearman_with(x: &[f64], y: &[f64], method: PValueMethod) -> Option<Spearman> {
    let n = x.len();
    if n != y.len() || n < 3 || x.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    let (rx, ry) = (ranks(x), ranks(y));
    let rho = pearson(&rx, &ry)?;
    let p_value = match method {
        PValueMethod::TDistribution => t_test_p(rho, n),
        PValueMethod::Exact if n <= 10 => exact_p(&rx, &ry, rho),
        PValueMethod::Exact => return None,
    };
    Some(Spearman { rho, p_value, n, method })
}

/// The two-sided p-value of a correlation `r` of `n` pairs from t = r·√((n−2)/(1−r²)).
pub fn t_test_p(r: f64, n: usize) -> f64 {
    let df = n.saturating_sub(2) as f64;
    if df <= 0.0 {
        return 1.0;
    }
    let r2 = (r * r).min(1.0);
    if r2 >= 1.0 {
        return 0.0;
    }
    let t2 = df * r2 / (1.0 - r2);
    student_t_two_sided(t2.sqrt(), df)
}

/// P(|T| ≥ |t|) for Student's t with `df` degrees of freedom (`statrs`); NaN for a `df` that
/// is not positive.
pub fn student_t_two_sided(t: f64, df: f64) -> f64 {
    if !t.is_finite() {
        return if t.is_nan() { f64::NAN } else { 0.0 };
    }
    match StudentsT::new(0.0, 1.0, df) {
        Ok(dist) => (2.0 * dist.sf(t.abs())).clamp(0.0, 1.0),
        Err(_) => f64::NAN,
    }
}

/// The exact two-sided permutation p-value: the share of the n! pairings of the ranks whose
/// |ρ| is at least the observed one.
fn exact_p(rx: &[f64], ry: &[f64], rho: f64) -> f64 {
    // Both rank sets are fixed under permutation, so ρ is an increasing affine function of
    // Σ rx·ry: count through that sum, which is cheaper than recomputing ρ.
    let n = rx.len() as f64;
    let mean = (n + 1.0) / 2.0;
    let sxx: f64 = rx.iter().map(|r| (r - mean) * (r - mean)).sum();
    let syy: f64 = ry.iter().map(|r| (r - mean) * (r - mean)).sum();
    let scale = (sxx * syy).sqrt();
    let threshold = rho.abs() * scale - 1e-9 * scale.max(1.0);
    let mut perm: Vec<f64> = ry.to_vec();
    let (mut hits, mut total) = (0u64, 0u64);
    let mut count = |p: &[f64]| {
        let s: f64 = rx.iter().zip(p).map(|(a, b)| (a - mean) * (b - mean)).sum();
        total += 1;
        if s.abs() >= threshold {
            hits += 1;
        }
    };
    // Heap's algorithm, iterative: every permutation once.
    let k = perm.len();
    let mut c = vec![0usize; k];
    count(&perm);
    let mut i = 1;
    while i < k {
        if c[i] < i {
            if i % 2 == 0 {
                perm.swap(0, i);
            } else {
                perm.swap(c[i], i);
            }
            count(&perm);
            c[i] += 1;
            i = 1;
        } else {
            c[i] = 0;
            i += 1;
        }
    }
    hits as f64 / total as f64
}

/// The Jonckheere–Terpstra test of ordered groups for a decreasing trend.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Jonckheere {
    /// J = Σ over pairs of groups i < j (in the given order) of the pairs (x in i, y in j)
    /// with y > x, a tie counting one half.
    pub statistic: f64,
    /// E\[J\] under the null hypothesis (the groups are one population): (N² − Σ nᵢ²)/4.
    pub mean: f64,
    /// Var\[J\] under the null, with the correction for ties (Hollander & Wolfe 2014, §6.2).
    pub variance: f64,
    /// (J − E\[J\]) / √Var\[J\], without continuity correction.
    pub z: f64,
    /// One-sided p-value for a *decreasing* trend (values fall from the first group to the
    /// last), from the normal approximation: Φ(z), small when J is small.
    pub p_value: f64,
    /// Number of values.
    pub n: usize,
    /// Number of groups that hold a value.
    pub groups: usize,
}

/// The Jonckheere–Terpstra test on `groups`, in the order of the alternative (increasing
/// level), for a decreasing trend: J, its mean and tie-corrected variance under the null, and
/// the one-sided normal-approximation p-value Φ((J − E)/√Var). `None` with fewer than two
/// non-empty groups, a value that is not finite, or a variance of zero (every value tied).
///
/// Var\[J\] = \[N(N−1)(2N+5) − Σ nᵢ(nᵢ−1)(2nᵢ+5) − Σ tₖ(tₖ−1)(2tₖ+5)]/72
///        + [Σ nᵢ(nᵢ−1)(nᵢ−2)]·[Σ tₖ(tₖ−1)(tₖ−2)] / [36 N(N−1)(N−2)]
///        + [Σ nᵢ(nᵢ−1)]·[Σ tₖ(tₖ−1)] / [8 N(N−1)],
/// nᵢ the group sizes, tₖ the sizes of the groups of tied values: the variance of J over every
/// permutation of the values among the groups, which the tests check by enumeration.
pub fn jonckheere_decreasing(groups: &[Vec<f64>]) -> Option<Jonckheere> {
    let groups: Vec<&Vec<f64>> = groups.iter().filter(|g| !g.is_empty()).collect();
    if groups.len() < 2 || groups.iter().any(|g| g.iter().any(|v| !v.is_finite())) {
        return None;
    }
    let mut statistic = 0.0;
    for (i, a) in groups.iter().enumerate() {
        for b in &groups[i + 1..] {
            for x in a.iter() {
                for y in b.iter() {
                    statistic += match y.total_cmp(x) {
                        std::cmp::Ordering::Greater => 1.0,
                        std::cmp::Ordering::Equal => 0.5,
                        std::cmp::Ordering::Less => 0.0,
                    };
                }
            }
        }
    }
    let sizes: Vec<f64> = groups.iter().map(|g| g.len() as f64).collect();
    let mut all: Vec<f64> = groups.iter().flat_map(|g| g.iter().copied()).collect();
    all.sort_by(f64::total_cmp);
    let mut ties = Vec::new();
    let mut i = 0;
    while i < all.len() {
        let j = all[i..].iter().take_while(|v| **v == all[i]).count();
        ties.push(j as f64);
        i += j;
    }
    let n = all.len() as f64;
    let sum = |v: &[f64], f: &dyn Fn(f64) -> f64| v.iter().map(|x| f(*x)).sum::<f64>();
    let a = |x: f64| x * (x - 1.0) * (2.0 * x + 5.0);
    let b = |x: f64| x * (x - 1.0) * (x - 2.0);
    let c = |x: f64| x * (x - 1.0);
    let mean = (n * n - sum(&sizes, &|x| x * x)) / 4.0;
    let mut variance = (a(n) - sum(&sizes, &a) - sum(&ties, &a)) / 72.0;
    if n > 2.0 {
        variance += sum(&sizes, &b) * sum(&ties, &b) / (36.0 * b(n));
    }
    variance += sum(&sizes, &c) * sum(&ties, &c) / (8.0 * c(n));
    if variance.is_nan() || variance <= 0.0 {
        return None;
    }
    let z = (statistic - mean) / variance.sqrt();
    let normal = statrs::distribution::Normal::standard();
    Some(Jonckheere {
        statistic,
        mean,
        variance,
        z,
        p_value: normal.cdf(z).clamp(0.0, 1.0),
        n: all.len(),
        groups: groups.len(),
    })
}

/// The `q`-quantile (0–1) of `sorted` (ascending), interpolating linearly between order
/// statistics (numpy's default, Hyndman–Fan type 7). `None` for an empty sample.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() || !q.is_finite() {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// The `q`-quantile of the finite values of `values` (see [`quantile_sorted`]).
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    quantile_sorted(&v, q)
}

/// Five-number summary of a sample: what a box plot draws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FiveNumbers {
    /// Smallest value.
    pub min: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest value.
    pub max: f64,
    /// Sample size.
    pub n: usize,
}

impl FiveNumbers {
    /// The summary of the finite values of `values`; `None` when there are none.
    pub fn of(values: &[f64]) -> Option<Self> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        Some(Self {
            min: *v.first()?,
            q1: quantile_sorted(&v, 0.25)?,
            median: quantile_sorted(&v, 0.5)?,
            q3: quantile_sorted(&v, 0.75)?,
            max: *v.last()?,
            n: v.len(),
        })
    }

    /// The interquartile range, q3 − q1.
    pub fn iqr(&self) -> f64 {
        self.q3 - self.q1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn ties_take_the_mean_of_their_ranks() {
        assert_eq!(ranks(&[10.0, 20.0, 20.0, 5.0]), vec![2.0, 3.5, 3.5, 1.0]);
        assert_eq!(ranks(&[1.0, 1.0, 1.0]), vec![2.0, 2.0, 2.0]);
    }

    #[test]
    fn ln_gamma_matches_factorials_and_the_half() {
        // The log-gamma under statrs' incomplete beta, which the t p-value rests on.
        use statrs::function::gamma::ln_gamma;
        assert!(close(ln_gamma(1.0), 0.0, 1e-14));
        assert!(close(ln_gamma(5.0), 24f64.ln(), 1e-13));
        assert!(close(ln_gamma(0.5), std::f64::consts::PI.sqrt().ln(), 1e-14));
        assert!(close(ln_gamma(0.1), 2.252_712_651_734_206, 1e-12));
    }

    #[test]
    fn student_t_matches_closed_forms_and_tables() {
        // df = 1 is Cauchy: P(|T| ≥ 1) = 1/2. df = 2: P(|T| ≥ t) = 1 − t/√(2 + t²).
        assert!(close(student_t_two_sided(1.0, 1.0), 0.5, 1e-12));
        for t in [0.3f64, 1.0, 2.5, 7.0] {
            let expected = 1.0 - t / (2.0 + t * t).sqrt();
            assert!(close(student_t_two_sided(t, 2.0), expected, 1e-12), "t = {t}");
        }
        // Table critical values: two-sided 5 % at df = 10 is 2.228, 1 % at df = 30 is 2.750.
        assert!(close(student_t_two_sided(2.228_138_851_986, 10.0), 0.05, 1e-9));
        assert!(close(student_t_two_sided(2.749_995_653_8, 30.0), 0.01, 1e-8));
        assert_eq!(student_t_two_sided(0.0, 5.0), 1.0);
    }

    #[test]
    fn spearman_matches_scipys_documented_example() {
        // scipy.stats.spearmanr([1, 2, 3, 4, 5], [5, 6, 7, 8, 7]):
        // statistic = 0.8207826816681233, pvalue = 0.08858700531354381 (t approximation).
        let s = spearman_with(
            &[1.0, 2.0, 3.0, 4.0, 5.0],
            &[5.0, 6.0, 7.0, 8.0, 7.0],
            PValueMethod::TDistribution,
        )
        .unwrap();
        assert!(close(s.rho, 0.820_782_681_668_123_3, 1e-12), "{}", s.rho);
        assert!(close(s.p_value, 0.088_587_005_313_543_81, 1e-10), "{}", s.p_value);
        // The exact permutation p-value of the same pairs: 16 of the 120 pairings reach |ρ|.
        let e = spearman(&[1.0, 2.0, 3.0, 4.0, 5.0], &[5.0, 6.0, 7.0, 8.0, 7.0]).unwrap();
        assert_eq!(e.method, PValueMethod::Exact);
        assert!(close(e.p_value, 16.0 / 120.0, 1e-12), "{}", e.p_value);
    }

    #[test]
    fn exact_p_counts_permutations_by_hand() {
        // n = 4, one adjacent swap: ρ = 0.8. |ρ| ≥ 0.8 for the identity, the three adjacent
        // swaps and their four mirror images: 8 of 24.
        let s = spearman(&[1.0, 2.0, 3.0, 4.0], &[2.0, 1.0, 3.0, 4.0]).unwrap();
        assert!(close(s.rho, 0.8, 1e-12) && close(s.p_value, 1.0 / 3.0, 1e-12), "{s:?}");
        // A perfect inverse order of five: only it and the identity reach |ρ| = 1.
        let s = spearman(&[1.0, 2.0, 3.0, 4.0, 5.0], &[9.0, 7.0, 5.0, 3.0, 1.0]).unwrap();
        assert!(close(s.rho, -1.0, 1e-12) && close(s.p_value, 2.0 / 120.0, 1e-12), "{s:?}");
    }

    #[test]
    fn ties_in_both_samples_match_a_brute_force_reference() {
        // Reference values from an independent brute force (every permutation; 30-digit
        // quadrature of the t density for the approximation).
        let x = [1.0, 2.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let y = [3.0, 1.0, 2.0, 2.0, 5.0, 7.0, 6.0];
        let s = spearman(&x, &y).unwrap();
        assert!(close(s.rho, 0.718_181_818_181_818_2, 1e-12), "{}", s.rho);
        assert!(close(s.p_value, 0.075, 1e-12), "{}", s.p_value);
        let t = spearman_with(&x, &y, PValueMethod::TDistribution).unwrap();
        assert!(close(t.p_value, 0.069_095_618_892_648_81, 1e-10), "{}", t.p_value);
    }

    #[test]
    fn larger_samples_use_the_t_approximation() {
        let x = [0.5, 1.2, 3.3, 2.1, 4.8, 5.5, 6.1, 7.7, 6.9, 9.0, 10.2, 8.8, 12.5, 11.1, 13.0];
        let y = [2.0, 1.0, 2.5, 4.0, 3.0, 6.5, 5.0, 5.0, 8.0, 7.5, 9.0, 12.0, 10.0, 11.0, 9.5];
        let s = spearman(&x, &y).unwrap();
        assert_eq!(s.method, PValueMethod::TDistribution);
        assert!(close(s.rho, 0.886_506_162_748_376_5, 1e-12), "{}", s.rho);
        assert!(close(s.p_value, 1.072_609_356_010_105e-5, 1e-12), "{}", s.p_value);
    }

    #[test]
    fn undefined_cases_give_none_not_a_panic() {
        assert!(spearman(&[1.0, 2.0], &[2.0, 1.0]).is_none());
        assert!(spearman(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_none());
        assert!(spearman(&[1.0, f64::NAN, 3.0], &[1.0, 2.0, 3.0]).is_none());
        assert!(spearman(&[1.0, 2.0, 3.0], &[1.0, 2.0]).is_none());
    }

    /// J of `groups` from its definition, and the mean and variance of J over every
    /// permutation of the values among groups of the same sizes (Heap's algorithm).
    fn jonckheere_by_enumeration(groups: &[Vec<f64>]) -> (f64, f64, f64) {
        fn j(values: &[f64], sizes: &[usize]) -> f64 {
            let mut bounds = vec![0];
            for n in sizes {
                bounds.push(bounds.last().unwrap() + n);
            }
            let mut s = 0.0;
            for gi in 0..sizes.len() {
                for gj in gi + 1..sizes.len() {
                    for x in &values[bounds[gi]..bounds[gi + 1]] {
                        for y in &values[bounds[gj]..bounds[gj + 1]] {
                            s += if y > x {
                                1.0
                            } else if y == x {
                                0.5
                            } else {
                                0.0
                            };
                        }
                    }
                }
            }
            s
        }
        let sizes: Vec<usize> = groups.iter().map(Vec::len).collect();
        let mut v: Vec<f64> = groups.concat();
        let observed = j(&v, &sizes);
        let mut all = vec![j(&v, &sizes)];
        let mut c = vec![0usize; v.len()];
        let mut i = 1;
        while i < v.len() {
            if c[i] < i {
                if i % 2 == 0 {
                    v.swap(0, i)
                } else {
                    v.swap(c[i], i)
                }
                all.push(j(&v, &sizes));
                c[i] += 1;
                i = 1;
            } else {
                c[i] = 0;
                i += 1;
            }
        }
        let mean = all.iter().sum::<f64>() / all.len() as f64;
        let var = all.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / all.len() as f64;
        (observed, mean, var)
    }

    #[test]
    fn jonckheere_matches_its_definition_and_the_permutation_variance_with_ties() {
        // Three groups with ties within and across them (5 three times, 2 three times).
        let groups = vec![vec![4.0, 5.0, 5.0], vec![3.0, 5.0, 2.0], vec![1.0, 2.0]];
        let jt = jonckheere_decreasing(&groups).unwrap();
        let (j, mean, var) = jonckheere_by_enumeration(&groups);
        assert_eq!(jt.statistic, j);
        assert!(close(jt.mean, mean, 1e-9) && close(jt.variance, var, 1e-9), "{jt:?} vs {mean} {var}");
        // The same numbers from an independent Python brute force over all 8! permutations,
        // with Φ from math.erf: J = 2.5, E = 10.5, Var = 13.339285714285714,
        // z = −2.1904013557024014, p = Φ(z) = 0.014247570897537865.
        assert_eq!((jt.statistic, jt.mean, jt.n, jt.groups), (2.5, 10.5, 8, 3));
        assert!(close(jt.variance, 13.339_285_714_285_714, 1e-12));
        assert!(close(jt.z, -2.190_401_355_702_401_4, 1e-12));
        assert!(close(jt.p_value, 0.014_247_570_897_537_865, 1e-12));
    }

    #[test]
    fn jonckheere_without_ties_uses_the_plain_variance_and_sees_no_trend_upwards() {
        // No ties: Var = [N²(2N+3) − Σ nᵢ²(2nᵢ+3)]/72 = (81·21 − 3·81)/72 = 20.25. Python brute
        // force over 9! permutations: J = 2, z = −2.5555555555555554, p = 0.0053009217842432954.
        let falling = vec![vec![9.1, 8.4, 7.7], vec![8.0, 6.2, 5.5], vec![6.0, 4.9, 3.3]];
        let jt = jonckheere_decreasing(&falling).unwrap();
        assert_eq!((jt.statistic, jt.mean, jt.variance), (2.0, 13.5, 20.25));
        assert!(close(jt.p_value, 0.005_300_921_784_243_295, 1e-12));
        // The groups reversed rise: the one-sided test for a fall finds none (p near 1).
        let rising: Vec<Vec<f64>> = falling.iter().rev().cloned().collect();
        assert!(jonckheere_decreasing(&rising).unwrap().p_value > 0.99);
        // Undefined: one group, an empty group only, all values tied, a NaN.
        assert!(jonckheere_decreasing(&[vec![1.0, 2.0]]).is_none());
        assert!(jonckheere_decreasing(&[vec![1.0, 2.0], vec![]]).is_none());
        assert!(jonckheere_decreasing(&[vec![1.0, 1.0], vec![1.0]]).is_none());
        assert!(jonckheere_decreasing(&[vec![1.0, f64::NAN], vec![2.0]]).is_none());
    }

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), Some(2.5));
        assert_eq!(quantile(&v, 0.25), Some(1.75));
        let f = FiveNumbers::of(&[4.0, 1.0, f64::NAN, 3.0, 2.0]).unwrap();
        assert_eq!((f.min, f.q1, f.median, f.q3, f.max, f.n), (1.0, 1.75, 2.5, 3.25, 4.0, 4));
        assert_eq!(f.iqr(), 1.5);
        assert!(FiveNumbers::of(&[]).is_none());
    }
}
