//! Numbers for people: the one formatter every message, table and report line uses. A leaf: it
//! depends on nothing else in the crate.

/// A number for people: integers without a decimal point, short decimals as Rust prints them,
/// long ones cut to six significant digits (`-2.69897` for log10(0.002)). Plans keep the exact
/// value in JSON; this is only for text and messages.
pub fn fmt_num(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        return format!("{}", x as i64);
    }
    let s = format!("{x}");
    if s.len() <= 9 || !x.is_finite() {
        return s;
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..10).contains(&mag) {
        return format!("{x:.5e}");
    }
    let decimals = (5 - mag).max(0) as usize;
    let t = format!("{x:.decimals$}");
    let t = if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    };
    if t == "-0" { "0".into() } else { t }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmt_num_is_short() {
        assert_eq!(fmt_num(256.0), "256");
        assert_eq!(fmt_num(0.002), "0.002");
        assert_eq!(fmt_num(-0.3), "-0.3");
        assert_eq!(fmt_num(0.002f64.log10()), "-2.69897");
        assert_eq!(fmt_num(1.0 - 10f64.powf(-0.3)), "0.498813");
        assert_eq!(fmt_num(1e-5), "0.00001");
    }
}
