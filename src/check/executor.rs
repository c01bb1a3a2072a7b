//! `control.executor`: where evaluations run (local, or Slurm job steps). Nothing here
//! changes a result, so nothing here is part of the plan's fingerprint.

use super::{Cx, keys};
use crate::diagnostic as d;
use crate::executor::{Executor, ExecutorKind};
use crate::syntax::{Node, NodeKind};

/// Reads `control.executor` (a table, or just its type: `executor = "slurm"`); `None` only
/// on errors, which are all reported.
pub(super) fn executor(cx: &mut Cx, node: Option<&Node>, dim: usize) -> Option<Executor> {
    let Some(node) = node else {
        return Some(Executor::default());
    };
    let t = match &node.kind {
        NodeKind::Table(t) => Some(t),
        NodeKind::Str(_) => None,
        _ => {
            cx.push(d::wrong_type(
                "executor",
                node.span,
                "a table or `\"local\"`/`\"slurm\"`",
                node.kind_name(),
            ));
            return None;
        }
    };
    let get = |key: &str| match t {
        Some(t) => t.get(key),
        None if key == "type" => Some(node),
        None => None,
    };
    if let Some(t) = t {
        cx.keys(t, keys::EXECUTOR, "the executor");
    }
    let mut out = Executor::default();
    let mut ok = true;
    if let Some(n) = get("type") {
        match cx.string("type", n) {
            Some(s) => match ExecutorKind::parse(s) {
                Some(k) => out.kind = k,
                None => {
                    cx.push(d::unknown_choice("type", n.span, s, ExecutorKind::NAMES));
                    ok = false;
                }
            },
            None => ok = false,
        }
    }
    // With an unknown type, whether the Slurm settings are used is not known: no warning.
    let local = ok && out.kind == ExecutorKind::Local;
    if let Some(n) = get("workers") {
        match cx.count("workers", n, dim) {
            Some(w) => out.workers = Some(w),
            None => ok = false,
        }
    }
    if let Some(n) = get("retries") {
        match cx.count_or_zero("retries", n, dim) {
            Some(r) => out.retries = r,
            None => ok = false,
        }
    }
    if let Some(n) = get("cpus_per_task") {
        match cx.count("cpus_per_task", n, dim) {
            Some(c) => out.cpus_per_task = c,
            None => ok = false,
        }
    }
    for (key, slot) in [
        ("partition", &mut out.partition),
        ("mem", &mut out.mem),
        ("time", &mut out.time),
    ] {
        if let Some(n) = get(key) {
            match cx.string(key, n) {
                Some(s) if key == "time" && !crate::executor::valid_time(s) => {
                    cx.push(d::executor_bad_value(
                        key,
                        n.span,
                        s,
                        "minutes or [D-]HH:MM:SS, e.g. \"2:00:00\"",
                    ));
                    ok = false;
                }
                Some(s) if key == "mem" && !crate::executor::valid_mem(s) => {
                    cx.push(d::executor_bad_value(
                        key,
                        n.span,
                        s,
                        "a whole number with K, M, G or T, e.g. \"4G\"",
                    ));
                    ok = false;
                }
                Some(s) if !s.trim().is_empty() => *slot = Some(s.to_string()),
                Some(_) => {
                    cx.push(d::wrong_type(
                        key,
                        n.span,
                        "a non-empty string",
                        "an empty string",
                    ));
                    ok = false;
                }
                None => ok = false,
            }
        }
    }
    if let Some(n) = get("srun_args") {
        match &n.kind {
            NodeKind::Array(items) => {
                for i in items {
                    match cx.string("srun_args", i) {
                        Some(s) => out.srun_args.push(s.to_string()),
                        None => ok = false,
                    }
                }
            }
            _ => {
                cx.push(d::wrong_type(
                    "srun_args",
                    n.span,
                    "an array of strings",
                    n.kind_name(),
                ));
                ok = false;
            }
        }
    }
    if local {
        for key in ["partition", "cpus_per_task", "mem", "time", "srun_args"] {
            if let Some(n) = t.and_then(|t| t.entry(key)) {
                cx.push(d::executor_setting_unused(key, n.key_span));
            }
        }
    }
    ok.then_some(out)
}
