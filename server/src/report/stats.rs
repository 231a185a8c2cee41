//! Small statistics for comparing learning strategies over random seeds.
//!
//! The chapter compares strategies (random motor babbling, random goal
//! babbling, SAGG-RIAC, …) by their test reaching error over a handful of
//! seeds. These helpers give the summary numbers (mean ± sd, median) and the
//! two tests the comparison tables need: Welch's t-test for a pair of
//! strategies (it does not assume equal variances, which rarely hold between
//! strategies) and a one-way ANOVA for all strategies at once.

use statrs::distribution::{ContinuousCDF, Discrete, FisherSnedecor, Hypergeometric, StudentsT};

/// Mean and sample standard deviation (divisor n − 1).
///
/// The mean of an empty slice is NaN; the sd is 0 when there are fewer than
/// two values, so a single-seed run plots without an error band instead of
/// poisoning the plot with NaN.
pub fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let m = mean(xs);
    if xs.len() < 2 {
        return (m, 0.0);
    }
    (m, sample_variance(xs, m).sqrt())
}

/// Median (mean of the two middle values for an even count; NaN if empty).
///
/// Reported next to the mean because reaching errors are skewed: one seed
/// that never found a region can drag the mean far from the typical run.
pub fn median(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut sorted = xs.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mid = sorted.len() / 2;
    if sorted.len() % 2 == 1 { sorted[mid] } else { (sorted[mid - 1] + sorted[mid]) / 2.0 }
}

/// Result of a Welch two-sample t-test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TTest {
    /// t statistic, positive when the first sample has the larger mean.
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom (not an integer in general).
    pub df: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// Welch's unequal-variance t-test of `mean(a) == mean(b)`, two-sided.
///
/// Returns `None` when either sample has fewer than two values or both have
/// zero variance: the statistic is undefined then, and a made-up number
/// would be worse than none in a comparison table.
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Option<TTest> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (ma, mb) = (mean(a), mean(b));
    let (na, nb) = (a.len() as f64, b.len() as f64);
    // Squared standard errors of the two means.
    let sa = sample_variance(a, ma) / na;
    let sb = sample_variance(b, mb) / nb;
    if sa + sb == 0.0 {
        return None;
    }
    let t = (ma - mb) / (sa + sb).sqrt();
    let df = (sa + sb).powi(2) / (sa * sa / (na - 1.0) + sb * sb / (nb - 1.0));
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    Some(TTest { t, df, p: 2.0 * dist.sf(t.abs()) })
}

/// Result of a one-way analysis of variance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anova {
    /// F statistic: between-group mean square over within-group mean square.
    pub f: f64,
    /// k − 1 for k groups.
    pub df_between: f64,
    /// N − k for N values in total.
    pub df_within: f64,
    /// Upper-tail p-value of F.
    pub p: f64,
}

/// One-way ANOVA: do the group means differ at all?
///
/// Returns `None` when F is undefined: fewer than two groups, an empty
/// group, no within-group degrees of freedom (every group a single value),
/// or zero within-group variance.
pub fn one_way_anova(groups: &[&[f64]]) -> Option<Anova> {
    let k = groups.len();
    let n: usize = groups.iter().map(|g| g.len()).sum();
    if k < 2 || n <= k || groups.iter().any(|g| g.is_empty()) {
        return None;
    }
    let grand_mean = groups.iter().flat_map(|g| g.iter()).sum::<f64>() / n as f64;
    let (mut ss_between, mut ss_within) = (0.0, 0.0);
    for g in groups {
        let m = mean(g);
        ss_between += g.len() as f64 * (m - grand_mean).powi(2);
        ss_within += g.iter().map(|x| (x - m).powi(2)).sum::<f64>();
    }
    if ss_within == 0.0 {
        return None;
    }
    let df_between = (k - 1) as f64;
    let df_within = (n - k) as f64;
    let f = (ss_between / df_between) / (ss_within / df_within);
    let dist = FisherSnedecor::new(df_between, df_within).ok()?;
    Some(Anova { f, df_between, df_within, p: dist.sf(f) })
}

/// Fisher's exact test of two proportions, `a` of `n` against `b` of `m`
/// (say, runs that show a stage under two strategies), two-sided: the sum
/// of the probabilities of every table with the same margins that is no
/// more likely than the one seen. 1 when there is nothing to compare.
pub fn fisher_exact(a: u64, n: u64, b: u64, m: u64) -> f64 {
    let (total, successes) = (n + m, a + b);
    if n == 0 || m == 0 || successes == 0 || successes == total {
        return 1.0;
    }
    let Ok(h) = Hypergeometric::new(total, successes, n) else { return 1.0 };
    let seen = h.pmf(a);
    let lo = successes.saturating_sub(m);
    let hi = successes.min(n);
    // A relative tolerance, as R's fisher.test, so that ties in exact
    // arithmetic are not lost to rounding.
    let p: f64 = (lo..=hi).map(|k| h.pmf(k)).filter(|&q| q <= seen * (1.0 + 1e-7)).sum();
    p.min(1.0)
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Sum of squared deviations over n − 1; callers guarantee n ≥ 2.
fn sample_variance(xs: &[f64], mean: f64) -> f64 {
    xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (xs.len() - 1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(actual: f64, expected: f64, tol: f64) {
        assert!((actual - expected).abs() <= tol, "{actual} is not within {tol} of {expected}");
    }

    #[test]
    fn mean_sd_textbook_example() {
        // 2 4 4 4 5 5 7 9: mean 5, squared deviations sum to 32,
        // sample variance 32 / 7, sd = sqrt(32/7) = 2.138089935…
        let (m, sd) = mean_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        close(m, 5.0, 1e-12);
        close(sd, (32.0f64 / 7.0).sqrt(), 1e-12);
    }

    #[test]
    fn mean_sd_degenerate_inputs() {
        let (m, sd) = mean_sd(&[]);
        assert!(m.is_nan());
        assert_eq!(sd, 0.0);
        assert_eq!(mean_sd(&[3.5]), (3.5, 0.0));
    }

    #[test]
    fn median_odd_even_empty() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[7.0]), 7.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn welch_small_hand_worked() {
        // a = 1..5: mean 3, var 2.5, var/n = 0.5.
        // b = 2,4,..,12: mean 7, var 14, var/n = 7/3.
        // se² = 0.5 + 7/3 = 17/6, t = -4 / sqrt(17/6) = -2.3763541…
        // df = (17/6)² / (0.5²/4 + (7/3)²/5) = 6.9722557…
        // scipy.stats.ttest_ind(a, b, equal_var=False): p = 0.0492843382…
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [2.0, 4.0, 6.0, 8.0, 10.0, 12.0];
        let r = welch_t_test(&a, &b).unwrap();
        close(r.t, -4.0 / (17.0f64 / 6.0).sqrt(), 1e-12);
        close(r.df, (17.0f64 / 6.0).powi(2) / (0.0625 + 49.0 / 45.0), 1e-12);
        close(r.p, 0.049_284_338_206_730_53, 1e-9);
        // Swapping the samples flips t and keeps df and p.
        let s = welch_t_test(&b, &a).unwrap();
        close(s.t, -r.t, 1e-12);
        close(s.p, r.p, 1e-12);
    }

    #[test]
    fn welch_wikipedia_example_1() {
        // Wikipedia "Welch's t-test", example 1 (equal sizes, unequal
        // variances); scipy gives t = -2.4553564, df = 24.9885293,
        // p = 0.0213780015.
        let a = [27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1, 21.9, 22.6, 23.1, 19.6, 19.0, 21.7, 21.4];
        let b = [27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0, 24.8, 20.2, 21.9, 22.1, 22.9, 20.5, 24.4];
        let r = welch_t_test(&a, &b).unwrap();
        close(r.t, -2.455_356_398_286_006, 1e-9);
        close(r.df, 24.988_529_290_231_416, 1e-9);
        close(r.p, 0.021_378_001_462_866_992, 1e-9);
    }

    #[test]
    fn welch_undefined_cases() {
        assert_eq!(welch_t_test(&[1.0], &[1.0, 2.0]), None);
        assert_eq!(welch_t_test(&[1.0, 2.0], &[]), None);
        assert_eq!(welch_t_test(&[2.0, 2.0], &[5.0, 5.0, 5.0]), None);
        // One constant sample is fine as long as the other varies.
        assert!(welch_t_test(&[2.0, 2.0], &[4.0, 5.0, 6.0]).is_some());
    }

    #[test]
    fn anova_exact_small_groups() {
        // Groups {1,2,3} {4,5,6} {7,8,9}: grand mean 5, group means 2 5 8.
        // SSB = 3·(9 + 0 + 9) = 54, MSB = 54/2 = 27; SSW = 3·2 = 6, MSW = 6/6 = 1.
        // F = 27 on (2, 6) df. For d1 = 2 the upper tail is exact:
        // p = (1 + 2F/6)^-3 = 10^-3.
        let g: [&[f64]; 3] = [&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0], &[7.0, 8.0, 9.0]];
        let r = one_way_anova(&g).unwrap();
        close(r.f, 27.0, 1e-12);
        assert_eq!((r.df_between, r.df_within), (2.0, 6.0));
        close(r.p, 1e-3, 1e-12);
    }

    #[test]
    fn anova_textbook_unequal_means() {
        // a = 6 8 4 5 3 4 (mean 5), b = 8 12 9 11 6 8 (mean 9),
        // c = 13 9 11 8 7 12 (mean 10); grand mean 8.
        // SSB = 6·(9 + 1 + 4) = 84, MSB = 42; SSW = 16 + 24 + 28 = 68, MSW = 68/15.
        // F = 42 / (68/15) = 9.2647059; scipy.stats.f_oneway: p = 0.00239877733.
        let g: [&[f64]; 3] = [&[6.0, 8.0, 4.0, 5.0, 3.0, 4.0], &[8.0, 12.0, 9.0, 11.0, 6.0, 8.0], &[13.0, 9.0, 11.0, 8.0, 7.0, 12.0]];
        let r = one_way_anova(&g).unwrap();
        close(r.f, 42.0 * 15.0 / 68.0, 1e-12);
        assert_eq!((r.df_between, r.df_within), (2.0, 15.0));
        close(r.p, 0.002_398_777_329_392_908_3, 1e-9);
    }

    #[test]
    fn anova_undefined_cases() {
        let one: [&[f64]; 1] = [&[1.0, 2.0]];
        assert_eq!(one_way_anova(&one), None);
        let singletons: [&[f64]; 2] = [&[1.0], &[2.0]];
        assert_eq!(one_way_anova(&singletons), None);
        let with_empty: [&[f64]; 3] = [&[1.0, 2.0], &[], &[3.0, 4.0]];
        assert_eq!(one_way_anova(&with_empty), None);
        let constant: [&[f64]; 2] = [&[1.0, 1.0], &[2.0, 2.0]];
        assert_eq!(one_way_anova(&constant), None);
    }

    /// Hand-worked tables: 3 of 3 against 0 of 3 has probability 1/20 and
    /// its mirror image another 1/20 (p = 0.1); Fisher's tea taster, 3 of 4
    /// against 1 of 4, sums the tables with 3 or 1 successes on the first
    /// side, (16 + 16 + 1 + 1)/70 = 34/70; 5 of 5 against 0 of 5: 2/252.
    #[test]
    fn fisher_exact_matches_hand_worked_tables() {
        assert!((fisher_exact(3, 3, 0, 3) - 0.1).abs() < 1e-12);
        assert!((fisher_exact(3, 4, 1, 4) - 34.0 / 70.0).abs() < 1e-12);
        assert!((fisher_exact(5, 5, 0, 5) - 2.0 / 252.0).abs() < 1e-12);
        assert!((fisher_exact(2, 4, 2, 4) - 1.0).abs() < 1e-12);
        assert_eq!(fisher_exact(0, 2, 0, 2), 1.0, "nothing to compare");
        assert_eq!(fisher_exact(1, 0, 0, 3), 1.0);
    }
}
