//! The run journal: one JSON line per finished evaluation, appended and flushed before the
//! loop moves on, so a killed run loses nothing it had finished.
//!
//! Records are written in completion order (with `--jobs N` that is not always index order)
//! and carry their index `eval`; [`read`] returns them sorted by it. A torn last line (the
//! process was killed mid-write) is dropped on reading and cut off when the journal is
//! reopened for appending.

use crate::value::Params;
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{self, BufRead, BufReader, Write};
use std::path::Path;

/// Which phase of a run an evaluation belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The initial design and the sequential SPOT loop.
    Tune,
    /// Best vs. default after tuning.
    Validate,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Ok,
    Failed,
}

/// One finished evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Position in its phase, from 0: the n-th evaluation the plan called for.
    pub eval: usize,
    pub phase: Phase,
    /// 0 for the initial design, then the SPOT iteration that proposed the point.
    /// In validation: 0.
    pub iteration: usize,
    /// Validation only: which configuration (`tuned` or `default`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<String>,
    /// Tuning-scale coordinates, in dimension order.
    pub x: Vec<f64>,
    /// Natural-scale parameters, as the objective received them.
    pub params: Params,
    pub seed: u64,
    /// The objective's value; `None` when the evaluation failed.
    pub y: Option<f64>,
    pub status: Status,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    pub seconds: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub info: Option<serde_json::Value>,
}

/// Reads every complete record of a journal, sorted by (phase, eval). A missing file is an
/// empty journal. Lines that do not parse are skipped only if they are the last line (a torn
/// write); anywhere else they are an error, since that is not something spotlang writes.
pub fn read(path: &Path) -> io::Result<Vec<Record>> {
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e),
    };
    let lines: Vec<String> = BufReader::new(file).lines().collect::<io::Result<_>>()?;
    let mut out = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<Record>(line) {
            Ok(r) => out.push(r),
            Err(_) if i + 1 == lines.len() => {}
            Err(e) => {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!("{}: line {}: {e}", path.display(), i + 1),
                ));
            }
        }
    }
    out.sort_by_key(|r| (r.phase == Phase::Validate, r.eval));
    Ok(out)
}

/// An open journal, appending.
#[derive(Debug)]
pub struct Writer {
    file: File,
}

impl Writer {
    /// Opens (creating if needed) a journal for appending. A torn last line, left by a kill in
    /// the middle of a write, is cut off first so the next record starts on a fresh line.
    pub fn open(path: &Path) -> io::Result<Writer> {
        if let Ok(bytes) = std::fs::read(path) {
            let keep = match bytes.iter().rposition(|&b| b == b'\n') {
                Some(p) => p + 1,
                None => 0,
            };
            if keep < bytes.len() {
                let f = OpenOptions::new().write(true).open(path)?;
                f.set_len(keep as u64)?;
            }
        }
        let file = OpenOptions::new().create(true).append(true).open(path)?;
        Ok(Writer { file })
    }

    /// Appends one record and flushes it to the operating system.
    pub fn append(&mut self, record: &Record) -> io::Result<()> {
        let mut line = serde_json::to_string(record).map_err(io::Error::other)?;
        line.push('\n');
        self.file.write_all(line.as_bytes())?;
        self.file.flush()?;
        self.file.sync_data()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::Value;

    fn rec(eval: usize, y: Option<f64>) -> Record {
        Record {
            eval,
            phase: Phase::Tune,
            iteration: 0,
            config: None,
            x: vec![0.5, 2.0],
            params: [
                ("a".to_string(), Value::Num(0.5)),
                ("b".to_string(), Value::Int(2)),
            ]
            .into_iter()
            .collect(),
            seed: 1,
            y,
            status: if y.is_some() {
                Status::Ok
            } else {
                Status::Failed
            },
            error: y.is_none().then(|| "boom".to_string()),
            seconds: 0.25,
            info: None,
        }
    }

    #[test]
    fn round_trip_sorted_and_torn_line_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let mut w = Writer::open(&path).unwrap();
        w.append(&rec(1, Some(3.0))).unwrap();
        w.append(&rec(0, None)).unwrap();
        drop(w);
        // Simulate a kill in the middle of a write.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"{\"eval\": 2, \"pha").unwrap();
        drop(f);
        let got = read(&path).unwrap();
        assert_eq!(got, vec![rec(0, None), rec(1, Some(3.0))]);
        let mut w = Writer::open(&path).unwrap();
        w.append(&rec(2, Some(1.0))).unwrap();
        assert_eq!(read(&path).unwrap().len(), 3);
    }
}
