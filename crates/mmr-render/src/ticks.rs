//! Axis ticks: evenly spaced round values over a range, and labels with the digits their
//! spacing needs.

/// About `n` round ticks (steps of 1, 2, 2.5 or 5 times a power of ten) inside `[lo, hi]`.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step && out.len() < 50 {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

/// A tick label with as many digits as the tick spacing `step` needs to tell neighbouring
/// ticks apart (one beyond the step's first significant digit, for steps of 2.5 x 10^k),
/// in scientific notation for spacings below 1e-3 or values from 1e6 (a grasp error of
/// 1e-11 mm reads `2e-11`, not `0`).
pub fn fmt_tick(v: f64, step: f64) -> String {
    let step = if step.is_finite() && step > 0.0 {
        step
    } else {
        1.0
    };
    if v == 0.0 || v.abs() < 1e-9 * step {
        return "0".into();
    }
    let trim = |m: &str| -> String {
        if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            m.to_string()
        }
    };
    let step_exp = step.log10().floor();
    if step < 1e-3 || v.abs() >= 1e6 {
        let digits = ((v.abs().log10().floor() - step_exp + 1.0).max(0.0) as usize).min(8);
        let s = format!("{v:.digits$e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{exponent}", trim(mantissa))
    } else {
        let decimals = ((1.0 - step_exp).max(0.0) as usize).min(8);
        let s = trim(&format!("{v:.decimals$}"));
        if s == "-0" {
            "0".into()
        } else {
            s
        }
    }
}

/// The spacing of evenly spaced ticks (1 for fewer than two).
pub fn tick_step(ticks: &[f64]) -> f64 {
    match ticks {
        [a, b, ..] => b - a,
        _ => 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over ranges from 1e-11 to 1e4 wide (grasp errors in mm, margins in m, times in s),
    /// neighbouring tick labels differ and only a zero tick reads `0`.
    #[test]
    fn tick_labels_tell_neighbouring_ticks_apart() {
        let ranges = [
            (1.0e-11, 9.0e-11),
            (-2.0e-11, 3.0e-11),
            (0.05, 0.053),
            (0.0, 1.0),
            (0.0, 65.0),
            (0.0, 250.0),
            (-0.6, 0.6),
            (0.192, 0.220),
            (1.0e5, 4.0e6),
            (3.0e-4, 4.0e-4),
        ];
        for (lo, hi) in ranges {
            for n in [5, 8] {
                let ticks = nice_ticks(lo, hi, n);
                assert!(ticks.len() >= 2, "{lo}..{hi}: {ticks:?}");
                let step = tick_step(&ticks);
                let labels: Vec<String> = ticks.iter().map(|&v| fmt_tick(v, step)).collect();
                for w in labels.windows(2) {
                    assert_ne!(w[0], w[1], "{lo}..{hi} ({n} ticks): {labels:?}");
                }
                for (v, l) in ticks.iter().zip(&labels) {
                    assert_eq!(l == "0", *v == 0.0, "{lo}..{hi}: tick {v} labelled {l}");
                    let back: f64 = l
                        .parse()
                        .unwrap_or_else(|_| panic!("label {l} is not a number"));
                    assert!(
                        (back - v).abs() <= 0.5 * step,
                        "{lo}..{hi}: tick {v} labelled {l}"
                    );
                }
            }
        }
    }
}
