//! Intervals by the bootstrap, resampling seeds and floors: every seed of an arm is scored
//! on the same episodes, and episodes of one floor share its rooms and goals, so they are not
//! independent. One set of floors is drawn per resample and serves every seed drawn in it, so
//! a hard floor counts once for the arm, not once for each seed (drawing floors apart per seed
//! would average their luck out over the seeds and narrow the interval).

use serde::{Deserialize, Serialize};

/// Bootstrap resamples of each interval.
pub const RESAMPLES: usize = 2000;
/// The seed of the resampling (a table is the same every time it is made from the same
/// results).
const RESAMPLE_SEED: u64 = 0x0005_EED0_F570_D1E5;

/// How every interval of a study is made, in words (for the tables).
pub const INTERVAL_METHOD: &str = "95 % percentile bootstrap (2,000 resamples): seeds drawn with replacement and one set of the evaluation's floors drawn with replacement, with all their episodes, for every seed drawn (the seeds are scored on the same episodes)";

/// A mean and its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The mean over seeds of each seed's mean over its episodes.
    pub mean: f64,
    /// The interval's lower end.
    pub lo: f64,
    /// The interval's upper end.
    pub hi: f64,
}

impl Interval {
    /// `mean` with the 2.5 % and 97.5 % percentiles of the resampled `stats` (not empty).
    fn percentile(mean: f64, mut stats: Vec<f64>) -> Self {
        stats.sort_by(f64::total_cmp);
        let last = stats.len().saturating_sub(1);
        let at = |q: f64| stats[((q * last as f64).round() as usize).min(last)];
        Self {
            mean,
            lo: at(0.025),
            hi: at(0.975),
        }
    }

    /// `mean [lo, hi]` with three decimals.
    pub fn text(&self) -> String {
        format!("{:.3} [{:.3}, {:.3}]", self.mean, self.lo, self.hi)
    }
}

/// The mean of one seed's values on the floors `drawn` (indices, repeats counted), `None`
/// when none of them has a value in this seed.
fn seed_mean(seed: &[Vec<f64>], drawn: &[usize]) -> Option<f64> {
    let (sum, n) = drawn
        .iter()
        .filter_map(|&f| seed.get(f))
        .fold((0.0, 0usize), |(s, n), v| {
            (s + v.iter().sum::<f64>(), n + v.len())
        });
    (n > 0).then(|| sum / n as f64)
}

/// The mean and bootstrap interval of episode values grouped as `seeds[s][f]`: the values of
/// floor `f` in seed `s`'s evaluation, where `f` is the same floor in every seed (a seed
/// without values there has an empty or no entry). Each resample draws the seeds with
/// replacement and one set of floors, among those with a value in some seed, for all of them;
/// a drawn seed with no value on the drawn floors (people who drove other floors) is left out
/// of that resample, and a resample left with no seed is not counted. Seeds without values
/// are left out; `None` when no value is left (or, short of that, no resample counted).
pub fn bootstrap(seeds: &[Vec<Vec<f64>>]) -> Option<Interval> {
    let seeds: Vec<&Vec<Vec<f64>>> = seeds
        .iter()
        .filter(|floors| floors.iter().any(|v| !v.is_empty()))
        .collect();
    let floors = seeds.iter().map(|s| s.len()).max()?;
    let kept: Vec<usize> = (0..floors)
        .filter(|&f| {
            seeds
                .iter()
                .any(|s| s.get(f).is_some_and(|v| !v.is_empty()))
        })
        .collect();
    let means: Vec<f64> = seeds.iter().filter_map(|s| seed_mean(s, &kept)).collect();
    let mean = means.iter().sum::<f64>() / means.len() as f64;
    let mut rng = SplitMix(RESAMPLE_SEED);
    let mut stats = Vec::with_capacity(RESAMPLES);
    let mut drawn_seeds: Vec<&Vec<Vec<f64>>> = Vec::with_capacity(seeds.len());
    let mut drawn = vec![0usize; kept.len()];
    for _ in 0..RESAMPLES {
        drawn_seeds.clear();
        for _ in 0..seeds.len() {
            drawn_seeds.push(seeds[rng.below(seeds.len())]);
        }
        for d in drawn.iter_mut() {
            *d = kept[rng.below(kept.len())];
        }
        let (total, n) = drawn_seeds
            .iter()
            .filter_map(|s| seed_mean(s, &drawn))
            .fold((0.0, 0usize), |(t, n), m| (t + m, n + 1));
        if n > 0 {
            stats.push(total / n as f64);
        }
    }
    (!stats.is_empty()).then(|| Interval::percentile(mean, stats))
}

/// How the interval of a difference between two arms is made, in words (for the tables).
pub const DIFFERENCE_METHOD: &str = "the same floors drawn for both policies (they are scored on the same episodes), each policy's seeds drawn with replacement apart";

/// The mean and bootstrap interval of `a`'s mean minus `b`'s, each grouped as
/// [`bootstrap`]'s `seeds[s][f]`, where floor `f` is the same floor in every seed of both:
/// each resample draws one set of floors for both arms and each arm's seeds apart. Floors
/// without a value in some seed of either are left out; `None` when no floor is left or
/// the seeds do not all have the same floors.
pub fn bootstrap_difference(a: &[Vec<Vec<f64>>], b: &[Vec<Vec<f64>>]) -> Option<Interval> {
    let floors = a.first()?.len();
    if b.is_empty() || a.iter().chain(b).any(|s| s.len() != floors) {
        return None;
    }
    let kept: Vec<usize> = (0..floors)
        .filter(|&f| a.iter().chain(b).all(|s| !s[f].is_empty()))
        .collect();
    if kept.is_empty() {
        return None;
    }
    // Every kept floor has values in every seed of both arms, so each seed has a mean on any
    // draw of them.
    let mean_on = |seed: &[Vec<f64>], drawn: &[usize]| seed_mean(seed, drawn).unwrap_or(0.0);
    let arm_mean = |arm: &[Vec<Vec<f64>>], drawn: &[usize]| {
        arm.iter().map(|s| mean_on(s, drawn)).sum::<f64>() / arm.len() as f64
    };
    let mean = arm_mean(a, &kept) - arm_mean(b, &kept);
    let mut rng = SplitMix(RESAMPLE_SEED);
    let mut stats = Vec::with_capacity(RESAMPLES);
    let mut drawn = vec![0usize; kept.len()];
    let mut seeds: Vec<&Vec<Vec<f64>>> = Vec::new();
    for _ in 0..RESAMPLES {
        for d in drawn.iter_mut() {
            *d = kept[rng.below(kept.len())];
        }
        let mut diff = 0.0;
        for (arm, sign) in [(a, 1.0), (b, -1.0)] {
            seeds.clear();
            for _ in 0..arm.len() {
                seeds.push(&arm[rng.below(arm.len())]);
            }
            let m = seeds.iter().map(|s| mean_on(s, &drawn)).sum::<f64>() / seeds.len() as f64;
            diff += sign * m;
        }
        stats.push(diff);
    }
    Some(Interval::percentile(mean, stats))
}

/// SplitMix64: a small, fixed pseudo-random sequence.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n` > 0).
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next()) * n as u128) >> 64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_value_everywhere_has_no_spread_and_nothing_gives_none() {
        let same = vec![vec![vec![0.5; 10]; 12]; 2];
        let i = bootstrap(&same).unwrap();
        assert_eq!((i.mean, i.lo, i.hi), (0.5, 0.5, 0.5));
        assert_eq!(bootstrap(&[]), None);
        assert_eq!(bootstrap(&[vec![vec![]]]), None);
    }

    #[test]
    fn the_interval_holds_the_mean_widens_with_spread_and_repeats_exactly() {
        // Two seeds of 12 floors, 10 episodes each: success on floors 0..6 of seed 0 and
        // 0..4 of seed 1.
        let seed = |good: usize| -> Vec<Vec<f64>> {
            (0..12)
                .map(|f| vec![if f < good { 1.0 } else { 0.0 }; 10])
                .collect()
        };
        let data = vec![seed(6), seed(4)];
        let i = bootstrap(&data).unwrap();
        assert!((i.mean - (0.5 + 4.0 / 12.0) / 2.0).abs() < 1e-12);
        assert!(i.lo < i.mean && i.mean < i.hi, "{i:?}");
        // Whole floors at once: far wider than 240 independent episodes would give (±0.06).
        assert!(i.hi - i.lo > 0.2, "{i:?}");
        assert!(i.lo >= 0.0 && i.hi <= 1.0);
        let again = bootstrap(&data).unwrap();
        assert_eq!(
            (i.lo.to_bits(), i.hi.to_bits()),
            (again.lo.to_bits(), again.hi.to_bits())
        );
        // The same values spread over every floor: a narrower interval.
        let even: Vec<Vec<Vec<f64>>> = [6usize, 4]
            .iter()
            .map(|&good| {
                (0..12)
                    .map(|_| {
                        (0..10)
                            .map(|e| if e * 12 < good * 10 { 1.0 } else { 0.0 })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let spread = bootstrap(&even).unwrap();
        assert!(spread.hi - spread.lo < i.hi - i.lo, "{spread:?} vs {i:?}");
    }
    #[test]
    fn copies_of_a_seed_tell_nothing_more_about_the_floors() {
        // One seed of 12 floors with success on 5 of them, and the same evaluation four times
        // over: the floors' spread is the arm's, however many seeds saw the same floors.
        let one: Vec<Vec<f64>> = (0..12)
            .map(|f| vec![if f < 5 { 1.0 } else { 0.0 }; 10])
            .collect();
        let single = bootstrap(std::slice::from_ref(&one)).unwrap();
        let copies = bootstrap(&vec![one.clone(); 4]).unwrap();
        assert_eq!(single.mean.to_bits(), copies.mean.to_bits());
        let (w1, w4) = (single.hi - single.lo, copies.hi - copies.lo);
        assert!(w1 > 0.4, "{single:?}");
        assert!((w4 - w1).abs() < 0.1 * w1, "{single:?} vs {copies:?}");
        // Four seeds that each succeed on 5 floors, but other ones, do average their floors'
        // luck out: a narrower interval around the same mean.
        let apart: Vec<Vec<Vec<f64>>> = (0..4)
            .map(|s| {
                (0..12)
                    .map(|f| vec![if (f + 3 * s) % 12 < 5 { 1.0 } else { 0.0 }; 10])
                    .collect()
            })
            .collect();
        let spread = bootstrap(&apart).unwrap();
        assert!((spread.mean - single.mean).abs() < 1e-12);
        assert!(spread.hi - spread.lo < 0.8 * w1, "{spread:?} vs {single:?}");
    }

    #[test]
    fn seeds_on_other_floors_are_each_scored_on_their_own() {
        // Two raters who drove other floors of the same study: floors 0..3 and 3..6, lined up
        // with empty entries where a rater has none.
        let rater = |from: usize, value: f64| -> Vec<Vec<f64>> {
            (0..6)
                .map(|f| {
                    if (from..from + 3).contains(&f) {
                        vec![value; 2]
                    } else {
                        vec![]
                    }
                })
                .collect()
        };
        let i = bootstrap(&[rater(0, 1.0), rater(3, 0.0)]).unwrap();
        assert!((i.mean - 0.5).abs() < 1e-12, "{i:?}");
        assert!(
            i.lo <= i.mean && i.mean <= i.hi && i.lo >= 0.0 && i.hi <= 1.0,
            "{i:?}"
        );
        assert!(i.lo < 0.5 && i.hi > 0.5, "{i:?}");
        // A seed shorter than the others has no values on the floors it lacks.
        let short = bootstrap(&[rater(0, 1.0)[..3].to_vec(), rater(3, 0.0)]).unwrap();
        assert_eq!(
            (short.mean.to_bits(), short.lo.to_bits(), short.hi.to_bits()),
            (i.mean.to_bits(), i.lo.to_bits(), i.hi.to_bits())
        );
    }

    #[test]
    fn a_difference_draws_the_same_floors_for_both_arms() {
        // Arm a succeeds on floors 0..8, arm b on floors 0..6, in both seeds of each: the
        // difference is 2/12 on average and, with the floors drawn together, never below 0.
        let arm = |good: usize| -> Vec<Vec<Vec<f64>>> {
            (0..2)
                .map(|_| {
                    (0..12)
                        .map(|f| vec![if f < good { 1.0 } else { 0.0 }; 10])
                        .collect()
                })
                .collect()
        };
        let (a, b) = (arm(8), arm(6));
        let d = bootstrap_difference(&a, &b).unwrap();
        assert!((d.mean - 2.0 / 12.0).abs() < 1e-12, "{d:?}");
        assert!(d.lo >= 0.0 && d.lo <= d.mean && d.mean <= d.hi, "{d:?}");
        // Drawn apart, the two arms' intervals overlap: pairing is what tells them apart.
        let (ia, ib) = (bootstrap(&a).unwrap(), bootstrap(&b).unwrap());
        assert!(ia.lo < ib.hi, "{ia:?} {ib:?}");
        // No difference of an arm with itself; the same figures every time.
        let same = bootstrap_difference(&a, &a).unwrap();
        assert_eq!((same.mean, same.lo, same.hi), (0.0, 0.0, 0.0));
        let again = bootstrap_difference(&a, &b).unwrap();
        assert_eq!(
            (d.lo.to_bits(), d.hi.to_bits()),
            (again.lo.to_bits(), again.hi.to_bits())
        );
        // Floors empty somewhere are left out; floors that differ between seeds give none.
        let mut gaps = a.clone();
        gaps[1][11].clear();
        let left_out = bootstrap_difference(&gaps, &b).unwrap();
        assert!((left_out.mean - 2.0 / 11.0).abs() < 1e-12, "{left_out:?}");
        let mut short = b.clone();
        short[0].pop();
        assert_eq!(bootstrap_difference(&a, &short), None);
        assert_eq!(bootstrap_difference(&a, &[]), None);
        assert_eq!(
            bootstrap_difference(&[vec![vec![]; 12]], &[vec![vec![]; 12]]),
            None
        );
    }
}
