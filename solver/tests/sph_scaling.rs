//! The cost of an SPH step grows as the particle count N, as the cell
//! lists promise (a bounded number of neighbours each, every loop of the
//! step one pass over particles or pairs): timed here on the criterion
//! benchmarks' shear wave at N = 10⁴ and N = 16·10⁴, alone in its test
//! binary so that no other test shares the cores.

mod common;

use common::shear_wave;
use std::time::Instant;

/// The least time of one step [s] over `repetitions` runs of `steps`
/// steps each, after one step that builds the list and the buffers: the
/// least, since a shared machine only ever adds time.
fn step_time(n: usize, steps: usize, repetitions: usize) -> f64 {
    let (fluid, mut state) = shear_wave(n);
    fluid
        .step(1, &mut state, f64::INFINITY)
        .expect("a stable step");
    (0..repetitions)
        .map(|r| {
            let start = Instant::now();
            for k in 0..steps {
                let step = 2 + r * steps + k;
                fluid
                    .step(step, &mut state, f64::INFINITY)
                    .expect("a stable step");
            }
            start.elapsed().as_secs_f64() / steps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// From N = 10⁴ to 16·10⁴ the step's time grows as N^k with k between
/// 0.7 and 1.4 (1.02 to 1.09 observed, on one thread and on two).
/// Linear cost gives k = 1, a little more where the larger lists leave
/// the cache; an O(N log N) step would give about 1.1, which the band
/// admits, and one that scans all pairs (k = 2) or does O(N^1.5) work
/// fails it. The band's width is the timing noise of a shared two-core
/// machine on the least of seven repetitions (±15 % each, ±0.1 on k).
#[test]
fn a_step_costs_in_proportion_to_the_particles() {
    let (small, large) = (100, 400);
    let (t_small, t_large) = (step_time(small, 20, 7), step_time(large, 4, 7));
    let ratio = ((large * large) as f64) / ((small * small) as f64);
    let k = (t_large / t_small).ln() / ratio.ln();
    assert!(
        (0.7..=1.4).contains(&k),
        "t ∝ N^{k:.2}: {:.3} ms at N = {} and {:.3} ms at N = {}",
        t_small * 1e3,
        small * small,
        t_large * 1e3,
        large * large
    );
}
