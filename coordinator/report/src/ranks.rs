//! Rank tests for the claims about robot sizes: Kruskal-Wallis across groups and the
//! Mann-Whitney U test between two, both with the correction for ties and the large-sample
//! approximations (chi-square with k − 1 degrees of freedom; the normal). Written here because
//! no well-kept crate has them (statrs has the distributions, not the tests); with three groups
//! the chi-square tail is exp(−H/2), and the normal's is erfc from libm.

/// Midranks (1-based) of `values`, ties sharing their mean rank, and Σ(t³ − t) over the tie
/// groups.
fn ranks(values: &[f64]) -> (Vec<f64>, f64) {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut ties = 0.0;
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && values[order[j]] == values[order[i]] {
            j += 1;
        }
        let rank = (i + j + 1) as f64 / 2.0;
        for &k in &order[i..j] {
            ranks[k] = rank;
        }
        let t = (j - i) as f64;
        ties += t * t * t - t;
        i = j;
    }
    (ranks, ties)
}

/// A test's statistic and its p-value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Test {
    pub statistic: f64,
    pub p: f64,
}

/// The Kruskal-Wallis H test of whether `groups` come from one distribution; None for fewer
/// than two non-empty groups or no spread at all. The p-value is the chi-square
/// approximation's, exact in form for 2 and 3 groups (1 and 2 degrees of freedom).
pub fn kruskal_wallis(groups: &[Vec<f64>]) -> Option<Test> {
    let groups: Vec<&Vec<f64>> = groups.iter().filter(|g| !g.is_empty()).collect();
    if groups.len() < 2 {
        return None;
    }
    let all: Vec<f64> = groups.iter().flat_map(|g| g.iter().copied()).collect();
    let n = all.len() as f64;
    let (r, ties) = ranks(&all);
    let correction = 1.0 - ties / (n * n * n - n);
    if correction <= 0.0 {
        return None;
    }
    let mut start = 0;
    let mut sum = 0.0;
    for g in &groups {
        let rank_sum: f64 = r[start..start + g.len()].iter().sum();
        sum += rank_sum * rank_sum / g.len() as f64;
        start += g.len();
    }
    let h = (12.0 / (n * (n + 1.0)) * sum - 3.0 * (n + 1.0)) / correction;
    let p = match groups.len() {
        2 => libm::erfc((h / 2.0).sqrt()),
        3 => libm::exp(-h / 2.0),
        _ => return Some(Test { statistic: h, p: f64::NAN }),
    };
    Some(Test { statistic: h, p })
}

/// The Mann-Whitney U test of `a` against `b`, two-sided: U is `a`'s (the count of pairs in
/// which `a`'s value is the larger, ties counting half), p from the normal approximation with
/// the tie correction and a continuity correction of ½. None if either is empty or there is
/// no spread.
pub fn mann_whitney(a: &[f64], b: &[f64]) -> Option<Test> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    let all: Vec<f64> = a.iter().chain(b).copied().collect();
    let (r, ties) = ranks(&all);
    let u = r[..a.len()].iter().sum::<f64>() - n1 * (n1 + 1.0) / 2.0;
    let n = n1 + n2;
    let variance = n1 * n2 / 12.0 * ((n + 1.0) - ties / (n * (n - 1.0)));
    if variance <= 0.0 {
        return None;
    }
    let z = ((u - n1 * n2 / 2.0).abs() - 0.5).max(0.0) / variance.sqrt();
    Some(Test { statistic: u, p: libm::erfc(z / std::f64::consts::SQRT_2) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kruskal_wallis_of_three_separate_groups() {
        // Ranks 1-3, 4-6, 7-9: H = 12/90 · (36 + 225 + 576)/3 − 30 = 7.2, p = e^−3.6.
        let t = kruskal_wallis(&[vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0], vec![7.0, 8.0, 9.0]])
            .unwrap();
        assert!((t.statistic - 7.2).abs() < 1e-12, "{t:?}");
        assert!((t.p - (-3.6f64).exp()).abs() < 1e-12, "{t:?}");
        // The same values mixed across groups: no difference at all.
        let t = kruskal_wallis(&[vec![1.0, 5.0, 9.0], vec![2.0, 6.0, 7.0], vec![3.0, 4.0, 8.0]])
            .unwrap();
        assert!(t.statistic.abs() < 1e-12 && (t.p - 1.0).abs() < 1e-12, "{t:?}");
        assert_eq!(kruskal_wallis(&[vec![1.0, 1.0], vec![1.0]]), None, "no spread");
        assert_eq!(kruskal_wallis(&[vec![1.0, 2.0], vec![]]), None, "one group");
    }

    #[test]
    fn ties_share_their_mean_rank() {
        let (r, ties) = ranks(&[3.0, 1.0, 3.0, 2.0]);
        assert_eq!(r, [3.5, 1.0, 3.5, 2.0]);
        assert_eq!(ties, 6.0, "one pair: 2³ − 2");
    }

    #[test]
    fn mann_whitney_counts_the_pairs_a_wins() {
        // a beats b in all 9 pairs: U = 9; mean 4.5, variance 3·3·7/12 = 5.25,
        // z = (4.5 − 0.5)/√5.25, p = erfc(z/√2).
        let t = mann_whitney(&[4.0, 5.0, 6.0], &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(t.statistic, 9.0);
        let z = 4.0 / 5.25f64.sqrt();
        assert!((t.p - libm::erfc(z / std::f64::consts::SQRT_2)).abs() < 1e-12, "{t:?}");
        assert!((t.p - 0.0809).abs() < 1e-3, "{t:?}");
        let t = mann_whitney(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]).unwrap();
        assert_eq!(t.statistic, 0.0, "U is a's");
        assert_eq!(mann_whitney(&[], &[1.0]), None);
        assert_eq!(mann_whitney(&[2.0, 2.0], &[2.0]), None, "no spread");
    }
}
