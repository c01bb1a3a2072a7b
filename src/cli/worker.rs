//! `spotlang worker OBJECTIVE`: a built-in objective served over the JSON-lines protocol of
//! `docs/protocol.md` (one request per line on stdin, one reply per line on stdout), so it can
//! run wherever an external program can: as a Slurm job step, or locally for testing.
//!
//! Replies carry exactly what the in-process objective returns: `y` (written so that it reads
//! back bit for bit) and `info`, or `error` with the message the local run would journal.

use super::{EXIT_OK, EXIT_USAGE};
use crate::exec::{self, Task};
use crate::objective::{self, Context};
use crate::value::{Params, Value};
use std::io::{BufRead, Write};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The built-in objective to serve, e.g. `ddpg_pendulum` or `branin`.
    pub objective: String,
}

pub fn run(args: Args) -> ExitCode {
    let obj = match objective::build_by_name(&args.objective, &Context::default()) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("spotlang worker: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for line in stdin.lock().lines() {
        let Ok(line) = line else { break };
        if line.trim().is_empty() {
            continue;
        }
        let reply = answer(obj.as_ref(), &line);
        if writeln!(out, "{reply}").and_then(|_| out.flush()).is_err() {
            break;
        }
    }
    ExitCode::from(EXIT_OK)
}

/// The reply line to one request line.
pub fn answer(obj: &dyn objective::Objective, line: &str) -> serde_json::Value {
    use serde_json::{Value as J, json};
    let req: J = match serde_json::from_str(line) {
        Ok(v) => v,
        Err(e) => return json!({"id": null, "error": format!("request is not JSON: {e}")}),
    };
    let id = req.get("id").cloned().unwrap_or(J::Null);
    let seed = req.get("seed").and_then(J::as_u64);
    let params = req.get("params").and_then(J::as_object).map(|m| {
        m.iter()
            .map(|(k, v)| Ok((k.clone(), value(v).ok_or_else(|| k.clone())?)))
            .collect::<Result<Params, String>>()
    });
    let (params, seed) = match (params, seed) {
        (Some(Ok(p)), Some(s)) => (p, s),
        (Some(Err(k)), _) => {
            return json!({"id": id, "error": format!("parameter `{k}` is not a number or string")});
        }
        _ => return json!({"id": id, "error": "request needs `params` (an object) and `seed`"}),
    };
    let outcome = exec::evaluate_one(obj, &Task { params, seed });
    match outcome.result {
        Ok(ev) => match ev.info {
            Some(info) => json!({"id": id, "y": ev.y, "info": info}),
            None => json!({"id": id, "y": ev.y}),
        },
        Err(e) => json!({"id": id, "error": e.to_string()}),
    }
}

fn value(v: &serde_json::Value) -> Option<Value> {
    match v {
        serde_json::Value::Number(n) => match n.as_i64() {
            Some(i) if !n.is_f64() => Some(Value::Int(i)),
            _ => n.as_f64().map(Value::Num),
        },
        serde_json::Value::String(s) => Some(Value::Str(s.clone())),
        _ => None,
    }
}
