//! The run journal: one JSON line per finished evaluation, appended and flushed before the
//! loop moves on, so a killed run loses nothing it had finished.
//!
//! Records are written in completion order (with `--jobs N` that is not always index order)
//! and carry their index `eval`; [`read`] returns them sorted by it. A torn last line (the
//! process was killed mid-write) is dropped on reading and cut off when the journal is
//! reopened for appending; a last record that is complete but lacks its newline (a write torn
//! just before the `\n`, an editor that strips the final newline) is kept, on reading and on
//! reopening alike.
//!
//! **What a kill or a full disk can cost.** Each record reaches the operating system with one
//! `write` as soon as its evaluation finished, so killing spotlang (kill -9 included) loses
//! only the evaluations still running. The records are forced to the disk (`fsync`) when a
//! batch of evaluations has finished, and at least once a second while one runs, so a power
//! failure or an operating-system crash can cost at most the evaluations of that last second
//! or unfinished batch. A full disk fails the write of the record that does not fit; the run
//! stops with that error and every earlier record stays readable. One writer at a time: the
//! journal is locked while a [`Writer`] holds it.

use crate::value::Params;
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{self, BufRead, BufReader, Write};
use std::path::Path;
use std::time::{Duration, Instant};

/// Longest time a finished record waits for its `fsync` while a batch is still running.
const SYNC_EVERY: Duration = Duration::from_secs(1);

/// Which phase of a run an evaluation belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The initial design and the sequential SPOT loop.
    Tune,
    /// Best vs. default after tuning.
    Validate,
    /// Evaluations of earlier runs a warm-started run begins with (`control.warm_start`),
    /// copied from their journals; not part of the budget (docs/engine.md, "Warm start").
    Warm,
}

impl Phase {
    /// Journal order: warm-start evaluations, tuning, validation.
    fn rank(self) -> u8 {
        match self {
            Phase::Warm => 0,
            Phase::Tune => 1,
            Phase::Validate => 2,
        }
    }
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
    out.sort_by_key(|r| (r.phase.rank(), r.eval));
    Ok(out)
}

/// An open journal, appending; it holds the journal's lock until dropped.
#[derive(Debug)]
pub struct Writer {
    file: File,
    /// Records written since the last `fsync`.
    unsynced: usize,
    last_sync: Instant,
}

impl Writer {
    /// Opens (creating if needed) a journal for appending, and locks it: a second writer, in
    /// this process or another, is refused with [`io::ErrorKind::WouldBlock`]. A torn last
    /// line, left by a kill in the middle of a write, is cut off first so the next record
    /// starts on a fresh line; a complete last record without its newline gets the newline.
    /// A lock released within `fsio::LOCK_PATIENCE` is waited for (a child process
    /// between its `fork` and `exec` holds it for a moment: `fsio::try_lock_patiently`).
    pub fn open(path: &Path) -> io::Result<Writer> {
        let mut file = crate::fsio::open_append(path)?;
        if !crate::fsio::try_lock_patiently(&file)? {
            return Err(io::Error::new(
                io::ErrorKind::WouldBlock,
                "another spotlang process is writing this journal",
            ));
        }
        let bytes = std::fs::read(path)?;
        let keep = match bytes.iter().rposition(|&b| b == b'\n') {
            Some(p) => p + 1,
            None => 0,
        };
        if keep < bytes.len() {
            let tail = &bytes[keep..];
            let complete = std::str::from_utf8(tail)
                .is_ok_and(|t| serde_json::from_str::<Record>(t.trim()).is_ok());
            if complete {
                file.write_all(b"\n")?;
            } else {
                let f = OpenOptions::new().write(true).open(path)?;
                f.set_len(keep as u64)?;
            }
        }
        Ok(Writer {
            file,
            unsynced: 0,
            last_sync: Instant::now(),
        })
    }

    /// Appends one record with a single write to the operating system (a kill after this
    /// cannot lose it); forces it to the disk when the last `fsync` is a second old.
    pub fn append(&mut self, record: &Record) -> io::Result<()> {
        let mut line = serde_json::to_string(record).map_err(io::Error::other)?;
        line.push('\n');
        self.file.write_all(line.as_bytes())?;
        self.unsynced += 1;
        if self.last_sync.elapsed() >= SYNC_EVERY {
            self.sync()?;
        }
        Ok(())
    }

    /// Forces every record written so far to the disk; called when a batch has finished.
    pub fn sync(&mut self) -> io::Result<()> {
        if self.unsynced > 0 {
            self.file.sync_data()?;
            self.unsynced = 0;
        }
        self.last_sync = Instant::now();
        Ok(())
    }
}

impl Drop for Writer {
    fn drop(&mut self) {
        let _ = self.sync();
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

    #[test]
    fn a_complete_last_record_without_newline_is_kept() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let mut w = Writer::open(&path).unwrap();
        w.append(&rec(0, Some(3.0))).unwrap();
        drop(w);
        // The last record, complete but for its newline.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(
            serde_json::to_string(&rec(1, Some(2.0)))
                .unwrap()
                .as_bytes(),
        )
        .unwrap();
        drop(f);
        assert_eq!(read(&path).unwrap().len(), 2);
        let mut w = Writer::open(&path).unwrap();
        w.append(&rec(2, Some(1.0))).unwrap();
        drop(w);
        assert_eq!(
            read(&path).unwrap(),
            vec![rec(0, Some(3.0)), rec(1, Some(2.0)), rec(2, Some(1.0))]
        );
    }

    #[test]
    fn a_second_writer_is_refused_while_one_is_open() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let w = Writer::open(&path).unwrap();
        let second = Writer::open(&path).map(|_| ()).unwrap_err();
        assert_eq!(second.kind(), io::ErrorKind::WouldBlock);
        drop(w);
        assert!(Writer::open(&path).is_ok());
    }

    /// A lock released within moments (here by another open file of the journal, as a
    /// child process between fork and exec would hold it) is waited for, not reported as
    /// another writer.
    #[test]
    fn a_lock_released_within_moments_is_waited_for() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("journal.jsonl");
        let holder = crate::fsio::open_append(&path).unwrap();
        assert!(crate::fsio::try_lock(&holder).unwrap());
        let release = std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(100));
            drop(holder);
        });
        let w = Writer::open(&path);
        release.join().unwrap();
        assert!(w.is_ok(), "{w:?}");
    }
}
