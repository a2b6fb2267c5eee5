//! The diagnosis's rates under real-camera conditions (issue 13, `SynthOptions::realistic`),
//! over many seeds: 85 % of the noise variance correlated along x over 30 mm, two outlier
//! shots per file off by 2 mm, a third of the repeats, the held-out file a new session.
//!
//! The tests run a few seeds per case and hold the thresholds. The ignored
//! `report_rates` runs `INCHWORM_RATE_SEEDS` seeds (default 10) per case and prints every rate:
//! `cargo test --release -p inchworm --test diagnose_rates -- --ignored --nocapture report_rates`.

mod diagnose_conditions;

use diagnose_conditions::{rate, run_all, Outcome, Truth, OUTSIDE, PAIRS, SINGLE};

/// The seeds `first..first + n`.
fn seeds(first: u64, n: u64) -> std::ops::Range<u64> {
    first..first + n
}

fn single_cases(seeds: std::ops::Range<u64>) -> Vec<(Truth, u64)> {
    SINGLE.iter().flat_map(|s| seeds.clone().map(move |k| (Truth::Library(vec![s]), k))).collect()
}

fn pair_cases(seeds: std::ops::Range<u64>) -> Vec<(Truth, u64)> {
    PAIRS.iter().flat_map(|(a, b)| seeds.clone().map(move |k| (Truth::Library(vec![a, b]), k))).collect()
}

fn outside_cases(seeds: std::ops::Range<u64>) -> Vec<(Truth, u64)> {
    OUTSIDE.iter().flat_map(|s| seeds.clone().map(move |k| (Truth::Outside(s), k))).collect()
}

fn null_cases(seeds: std::ops::Range<u64>) -> Vec<(Truth, u64)> {
    seeds.map(|k| (Truth::Null, k)).collect()
}

/// Prints a rate and its failures; returns the share.
fn report(what: &str, outcomes: &[&Outcome], f: impl Fn(&Outcome) -> bool) -> f64 {
    let (ok, n, failing) = rate(outcomes, f);
    println!("{what}: {ok}/{n} = {:.0} %", 100.0 * ok as f64 / n.max(1) as f64);
    for line in failing.iter().take(12) {
        println!("{line}");
    }
    ok as f64 / n.max(1) as f64
}

fn by_case<'a>(outcomes: &'a [Outcome], prefix: &str) -> Vec<&'a Outcome> {
    outcomes.iter().filter(|o| o.case.starts_with(prefix)).collect()
}

#[test]
#[ignore = "minutes: the rates over many seeds (run in release with --ignored --nocapture)"]
fn report_rates() {
    let n: u64 = std::env::var("INCHWORM_RATE_SEEDS").ok().and_then(|v| v.parse().ok()).unwrap_or(10);
    let started = std::time::Instant::now();
    let single = run_all(&single_cases(seeds(1000, n)), 60);
    println!("single effects, seeds 1000..{}", 1000 + n);
    for spec in SINGLE {
        let of: Vec<&Outcome> = single.iter().filter(|o| o.case == *spec).collect();
        let first = rate(&of, |o| o.first_right).0;
        let sel = rate(&of, |o| o.all_selected).0;
        let chi = rate(&of, |o| o.chi2 <= 1.1).0;
        let chi_true = rate(&of, |o| o.chi2_true <= 1.1).0;
        println!("  {spec:40} first {first}/{n} selected {sel}/{n} χ²≤1.1 {chi}/{n} (true noise {chi_true}/{n})");
    }
    let all: Vec<&Outcome> = single.iter().collect();
    report("single: first pick right (or declared confusable)", &all, |o| o.first_right);
    report("single: selected", &all, |o| o.all_selected);
    report("single: held-out χ² ≤ 1.1 (estimated floor)", &all, |o| o.chi2 <= 1.1);
    report("single: held-out MSE ≤ 1.1 σ² (the file's true noise)", &all, |o| o.chi2_true <= 1.1);
    let pairs = run_all(&pair_cases(seeds(2000, n)), 60);
    println!("pairs, seeds 2000..{}", 2000 + n);
    let all: Vec<&Outcome> = pairs.iter().collect();
    report("pairs: both selected", &all, |o| o.all_selected);
    report("pairs: held-out χ² ≤ 1.1 (estimated floor)", &all, |o| o.chi2 <= 1.1);
    report("pairs: held-out MSE ≤ 1.1 σ² (the file's true noise)", &all, |o| o.chi2_true <= 1.1);
    let null = run_all(&null_cases(seeds(3000, 2 * n)), 60);
    println!("null, seeds 3000..{}", 3000 + 2 * n);
    let all: Vec<&Outcome> = null.iter().collect();
    report("null: nothing labelled and no unexplained structure", &all, |o| !o.labelled && !o.unexplained);
    report("null: nothing labelled", &all, |o| !o.labelled);
    report("null: no unexplained structure", &all, |o| !o.unexplained);
    let outside = run_all(&outside_cases(seeds(4000, n)), 60);
    println!("outside the library, seeds 4000..{}", 4000 + n);
    for spec in OUTSIDE {
        let of = by_case(&outside, &format!("outside {spec}"));
        report(&format!("  {spec}: unexplained and no confident wrong label"), &of, |o| {
            o.unexplained && !o.confident_wrong
        });
    }
    println!("({} s)", started.elapsed().as_secs());
}

/// Asserts that the share of `outcomes` satisfying `f` is at least `min`, listing the failures.
fn assert_rate(what: &str, outcomes: &[Outcome], min: f64, f: impl Fn(&Outcome) -> bool) {
    let all: Vec<&Outcome> = outcomes.iter().collect();
    let (ok, n, failing) = rate(&all, f);
    let share = ok as f64 / n.max(1) as f64;
    assert!(share >= min, "{what}: {ok}/{n} = {:.0} % < {:.0} %\n{}", 100.0 * share, 100.0 * min, failing.join("\n"));
}

/// Every canonical effect of either sign, two seeds each (1000, 1001): the first pick is it or
/// a declared-confusable stand-in, it is selected, and the held-out error after the fit is
/// within 10 % of the noise the held-out file really has (the true model's MSE on it: the
/// floor estimated from a few sparse repeats is itself uncertain by 10–20 %, which
/// `report_rates` shows separately).
#[test]
fn each_effect_of_either_sign_is_found_under_real_conditions() {
    let outcomes = run_all(&single_cases(seeds(1000, 2)), 60);
    assert_rate("first pick right", &outcomes, 0.9, |o| o.first_right);
    assert_rate("selected", &outcomes, 0.9, |o| o.all_selected);
    assert_rate("held-out MSE ≤ 1.1 σ²", &outcomes, 0.9, |o| o.chi2_true <= 1.1);
}

/// Pairs the library declares separable, three seeds each (2000–2002): both are selected.
#[test]
fn separable_pairs_are_both_selected() {
    let outcomes = run_all(&pair_cases(seeds(2000, 3)), 60);
    assert_rate("both selected", &outcomes, 0.9, |o| o.all_selected);
}

/// The same pairs: the held-out error after the fit is within 10 % of the file's true noise.
/// (Seed 2002's held-out block arches three neighbours at −1500 V, further than any train
/// shot: a parameter a few per cent off there costs 10–20 % of the noise, which the fit's
/// prewhitening and the parameter-level backward pass avoid.)
#[test]
fn separable_pairs_leave_only_noise_on_the_held_out_block() {
    let outcomes = run_all(&pair_cases(seeds(2000, 3)), 60);
    assert_rate("held-out MSE ≤ 1.1 σ²", &outcomes, 0.9, |o| o.chi2_true <= 1.1);
}

/// Null data with correlated noise and outliers, 20 seeds (3000–3019): nothing selected or
/// tentative and no unexplained structure in at least 95 %.
#[test]
fn null_data_raises_no_false_alarm() {
    let outcomes = run_all(&null_cases(seeds(3000, 20)), 60);
    assert_rate("no label and no unexplained structure", &outcomes, 0.95, |o| !o.labelled && !o.unexplained);
}

/// Effects outside the library, three seeds each (4000–4002): `unexplained_structure` is set
/// and no confident wrong label is given.
#[test]
fn effects_outside_the_library_are_flagged_without_a_confident_label() {
    let outcomes = run_all(&outside_cases(seeds(4000, 3)), 60);
    assert_rate("unexplained, no confident wrong label", &outcomes, 1.0, |o| o.unexplained && !o.confident_wrong);
}
