//! `spotlang compare`: the book's statistics on two samples from files.

use crate::analysis::stats::{self, Dist, Options};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Text,
    Json,
}

/// Compare a baseline with a candidate sample (smaller is better): one-sided test of
/// H0: μ ≤ 0 on d_i = baseline_i − candidate_i, power, Cohen's d, Hedges' g, severity and
/// sample size.
///
/// Each file holds numbers, one per line (blank lines and lines starting with `#` are
/// skipped), or is a CSV file with a header: then the column `y` is taken (e.g. a run's
/// results.csv), or `--column NAME`, or else the last column whose cells are all numbers.
/// Empty and NA cells (failed evaluations) are skipped and reported on stderr.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input files: numbers one per line (blank lines and lines starting with \
`#` skipped), or a CSV file with a header, from which the column `y` is read (e.g. a run's \
results.csv), or the column named by --column, or else the last column whose cells are all \
numbers. Empty and NA cells (failed evaluations) are skipped. The files pair line by line \
unless --unpaired. d_i = baseline_i − candidate_i: smaller is better, so a positive mean \
difference favours the candidate."
)]
pub struct Args {
    /// File with the baseline sample (e.g. the default configuration's results).
    pub baseline: PathBuf,
    /// File with the candidate sample (e.g. the tuned configuration's results).
    pub candidate: PathBuf,
    /// Significance level α of the one-sided test.
    #[arg(long, default_value_t = 0.05)]
    pub alpha: f64,
    /// Type II error β for the sample size.
    #[arg(long, default_value_t = 0.2)]
    pub beta: f64,
    /// Relevant difference Δ (objective units) for power, severity and sample size.
    #[arg(long, allow_hyphen_values = true)]
    pub delta: Option<f64>,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Student's t with the test's degrees of freedom instead of the normal distribution.
    #[arg(long)]
    pub t: bool,
    /// Independent samples (pooled standard deviation) instead of pairs by line.
    #[arg(long)]
    pub unpaired: bool,
    /// CSV column to read from both files (default: `y`, else the last numeric column).
    #[arg(long)]
    pub column: Option<String>,
}

/// The numbers of a sample file, and a note on where they came from.
pub fn read_sample(path: &Path, column: Option<&str>) -> Result<(Vec<f64>, String), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_sample(&text, column).map_err(|e| format!("{}: {e}", path.display()))
}

fn is_missing(cell: &str) -> bool {
    matches!(cell.trim(), "" | "NA" | "na" | "NaN" | "nan" | "null")
}

fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out.into_iter().map(|s| s.trim().to_string()).collect()
}

/// Parses a sample: numbers one per line, or a CSV with a header.
pub fn parse_sample(text: &str, column: Option<&str>) -> Result<(Vec<f64>, String), String> {
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    let Some(first) = lines.first() else {
        return Err("no numbers in the file".to_string());
    };
    let one_per_line = column.is_none() && !first.contains(',') && first.parse::<f64>().is_ok();
    if one_per_line {
        let mut v = Vec::new();
        let mut missing = 0;
        for (i, l) in lines.iter().enumerate() {
            if is_missing(l) {
                missing += 1;
                continue;
            }
            v.push(
                l.parse::<f64>()
                    .map_err(|_| format!("line {}: `{l}` is not a number", i + 1))?,
            );
        }
        return Ok((v, format!("one number per line, {missing} missing")));
    }
    let header = split_csv(first);
    let rows: Vec<Vec<String>> = lines[1..].iter().map(|l| split_csv(l)).collect();
    let numeric = |c: usize| {
        rows.iter().all(|r| {
            r.get(c)
                .is_some_and(|s| is_missing(s) || s.parse::<f64>().is_ok())
        }) && rows
            .iter()
            .any(|r| r.get(c).is_some_and(|s| !is_missing(s)))
    };
    let col = match column {
        Some(name) => header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("no column `{name}` (columns: {})", header.join(", ")))?,
        None => match header.iter().position(|h| h == "y") {
            Some(c) => c,
            None => (0..header.len())
                .rev()
                .find(|&c| numeric(c))
                .ok_or_else(|| "no numeric column".to_string())?,
        },
    };
    let mut v = Vec::new();
    let mut missing = 0;
    for (i, r) in rows.iter().enumerate() {
        let cell = r.get(col).map_or("", String::as_str);
        if is_missing(cell) {
            missing += 1;
            continue;
        }
        v.push(cell.parse::<f64>().map_err(|_| {
            format!(
                "row {}: `{cell}` in column `{}` is not a number",
                i + 2,
                header[col]
            )
        })?);
    }
    Ok((
        v,
        format!("CSV column `{}`, {missing} missing", header[col]),
    ))
}

pub fn run(args: Args) -> ExitCode {
    let mut samples = Vec::new();
    for path in [&args.baseline, &args.candidate] {
        match read_sample(path, args.column.as_deref()) {
            Ok((v, note)) => {
                if note.contains(", 0 missing") {
                    eprintln!("{}: {} values ({note})", path.display(), v.len());
                } else {
                    eprintln!(
                        "{}: {} values ({note}; missing cells skipped)",
                        path.display(),
                        v.len()
                    );
                }
                samples.push(v);
            }
            Err(e) => {
                eprintln!("spotlang compare: {e}");
                return ExitCode::from(super::EXIT_USAGE);
            }
        }
    }
    let opts = Options {
        alpha: args.alpha,
        beta: args.beta,
        delta: args.delta,
        dist: if args.t { Dist::T } else { Dist::Z },
        paired: !args.unpaired,
    };
    match stats::compare(&samples[0], &samples[1], &opts) {
        Ok(c) => {
            match args.format {
                Format::Text => print!("{}", c.to_text()),
                Format::Json => {
                    let mut v = serde_json::to_value(&c).unwrap_or_default();
                    if let Some(o) = v.as_object_mut() {
                        o.insert(
                            "severity_statement".to_string(),
                            c.severity_statement().into(),
                        );
                    }
                    println!(
                        "{}",
                        serde_json::to_string_pretty(&v).unwrap_or_else(|_| v.to_string())
                    );
                }
            }
            ExitCode::from(super::EXIT_OK)
        }
        Err(e) => {
            eprintln!("spotlang compare: {e}");
            ExitCode::from(super::EXIT_ERRORS)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_from_lines_and_csv() {
        let (v, _) = parse_sample("# header\n1.5\n\n2\nNA\n-3e2\n", None).unwrap();
        assert_eq!(v, vec![1.5, 2.0, -300.0]);
        let csv = "phase,eval,y,seconds,act\ntune,0,1.5,0.1,relu\ntune,1,,0.1,\"a,b\"\n";
        let (v, note) = parse_sample(csv, None).unwrap();
        assert_eq!(v, vec![1.5]);
        assert!(note.contains("`y`") && note.contains("1 missing"), "{note}");
        let csv = "a,score,label\n1,2.5,x\n2,3.5,y\n";
        assert_eq!(parse_sample(csv, None).unwrap().0, vec![2.5, 3.5]);
        assert_eq!(parse_sample(csv, Some("a")).unwrap().0, vec![1.0, 2.0]);
        assert!(parse_sample(csv, Some("zzz")).is_err());
        assert!(parse_sample("1\nfoo\n", None).is_err());
    }
}
