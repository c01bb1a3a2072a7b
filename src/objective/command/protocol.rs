//! The wire format: one JSON request line to the program, one JSON reply line back.
//!
//! Kept free of processes and threads so every way a reply can be wrong is testable on strings.
//! A reply either carries a value, or is a failure that leaves the program in step with us (an
//! error reply, a missing or non-numeric `y`), or is a failure after which nothing the program
//! says can be trusted (garbage, a reply to another request): those are `desynced` and the
//! caller restarts the program.
//!
//! Reasons never quote request ids: ids follow the order in which parallel workers were
//! asked, so a reason with an id would make the journal depend on `--jobs`. The ids go into
//! `detail`, which the program's log gets.

use crate::objective::{EvalError, Evaluation};
use crate::value::Params;
use serde::Serialize;

/// Longest excerpt of a bad line quoted in a failure reason.
const QUOTE_CHARS: usize = 160;

#[derive(Serialize)]
struct Request<'a> {
    id: u64,
    params: &'a Params,
    seed: u64,
}

/// The request line for one evaluation, newline included.
pub fn request_line(id: u64, params: &Params, seed: u64) -> String {
    let mut s = serde_json::to_string(&Request { id, params, seed })
        .expect("a map of string keys to plain numbers and strings always serializes");
    s.push('\n');
    s
}

/// A reply that yields no value.
#[derive(Debug, Clone, PartialEq)]
pub struct BadReply {
    /// What the evaluation is journalled with.
    pub error: EvalError,
    /// The program may be out of step (it printed something that is not the reply we asked
    /// for): kill it rather than send it another request.
    pub desynced: bool,
    /// What the log gets beyond the reason (ids).
    pub detail: Option<String>,
}

impl BadReply {
    fn in_step(reason: String) -> BadReply {
        BadReply {
            error: EvalError::Failed(reason),
            desynced: false,
            detail: None,
        }
    }

    fn desynced(reason: String) -> BadReply {
        BadReply {
            error: EvalError::Failed(reason),
            desynced: true,
            detail: None,
        }
    }
}

/// `line`, shortened to a readable excerpt and quoted (Rust debug quoting escapes control
/// characters, so a binary line cannot garble a terminal or a journal).
pub fn quote(line: &str) -> String {
    let trimmed = line.trim_end_matches(['\n', '\r']);
    let mut excerpt: String = trimmed.chars().take(QUOTE_CHARS).collect();
    if excerpt.len() < trimmed.len() {
        excerpt.push('…');
    }
    format!("{excerpt:?}")
}

/// `line` with the request id `expected` (as a JSON `"id": N` member) written as `<id>`, for
/// quoting in a reason: ids restart at 1 in a resumed session and follow the scheduling of
/// parallel workers, so a reason that quoted one would differ between equal runs.
fn without_id(line: &str, expected: u64) -> String {
    let digits = expected.to_string();
    let mut out = String::with_capacity(line.len());
    let mut rest = line;
    while let Some(at) = rest.find("\"id\"") {
        let (head, tail) = rest.split_at(at + 4);
        out.push_str(head);
        let after_ws = tail.trim_start();
        let Some(value) = after_ws.strip_prefix(':') else {
            rest = tail;
            continue;
        };
        let value_ws = value.trim_start();
        match value_ws.strip_prefix(digits.as_str()) {
            Some(end) if !end.starts_with(|c: char| c.is_ascii_digit() || c == '.') => {
                out.push_str(&tail[..tail.len() - value_ws.len()]);
                out.push_str("<id>");
                rest = end;
            }
            _ => rest = tail,
        }
    }
    out.push_str(rest);
    out
}

/// Interprets the reply line to request `expected`.
pub fn parse_reply(line: &str, expected: u64) -> Result<Evaluation, BadReply> {
    let parsed: serde_json::Value = match serde_json::from_str(line) {
        Ok(v) => v,
        Err(e) => return Err(unparsable(line, expected, &e)),
    };
    let Some(obj) = parsed.as_object() else {
        return Err(BadReply::desynced(format!(
            "garbage on stdout (a JSON reply object was expected): {}",
            quote(&without_id(line, expected))
        )));
    };
    match obj.get("id") {
        Some(id) if id.as_u64() == Some(expected) => {}
        Some(id) => {
            return Err(BadReply {
                detail: Some(format!("got id {id}, expected {expected}")),
                ..BadReply::desynced("reply to the wrong id".into())
            });
        }
        None => {
            return Err(BadReply::desynced(format!(
                "reply without an `id`: {}",
                quote(line)
            )));
        }
    }
    if let Some(err) = obj.get("error") {
        let msg = match err {
            serde_json::Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        return Err(BadReply::in_step(format!(
            "program reported an error: {msg}"
        )));
    }
    let y = match obj.get("y") {
        Some(serde_json::Value::Number(n)) => n.as_f64().filter(|y| y.is_finite()),
        Some(serde_json::Value::Null) => {
            return Err(BadReply::in_step(
                "y is null (NaN or no value); a finite number was expected".into(),
            ));
        }
        Some(other) => {
            return Err(BadReply::in_step(format!(
                "y is not a number: {}",
                quote(&other.to_string())
            )));
        }
        None => {
            return Err(BadReply::in_step(
                "reply has neither `y` nor `error`".into(),
            ));
        }
    };
    let Some(y) = y else {
        return Err(BadReply::in_step("y is not a finite number".into()));
    };
    let info = obj.get("info").filter(|v| !v.is_null()).cloned();
    Ok(Evaluation { y, info })
}

/// A line that is not JSON. Python's `json.dumps` writes NaN and infinities as bare `NaN` and
/// `Infinity`, which JSON does not allow; such a reply is recognised (by reparsing a copy with
/// those words nulled) so the reason says "NaN" rather than "garbage".
fn unparsable(line: &str, expected: u64, error: &serde_json::Error) -> BadReply {
    // Valid JSON whose number does not fit an f64 (`1e400`): serde_json refuses the value but
    // skips over the same text when it is ignored, so the line is a well-formed reply.
    #[derive(serde::Deserialize)]
    struct Id {
        id: Option<u64>,
    }
    if error.to_string().starts_with("number out of range")
        && let Ok(Id { id: Some(id) }) = serde_json::from_str::<Id>(line)
        && id == expected
    {
        return BadReply::in_step(
            "the reply holds a number too large for a 64-bit float (such as 1e400); y must \
             be a finite number"
                .into(),
        );
    }
    let nulled = line
        .replace("-Infinity", "null")
        .replace("Infinity", "null")
        .replace("NaN", "null");
    if let Ok(serde_json::Value::Object(obj)) = serde_json::from_str::<serde_json::Value>(&nulled)
        && obj.get("id").and_then(serde_json::Value::as_u64) == Some(expected)
        && obj.get("y").is_some_and(serde_json::Value::is_null)
    {
        let word = if line.contains("NaN") {
            "NaN"
        } else {
            "infinite"
        };
        return BadReply::in_step(format!("y is {word}; a finite number was expected"));
    }
    BadReply::desynced(format!(
        "garbage on stdout (not a JSON line): {}",
        quote(&without_id(line, expected))
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::Value;

    fn reason(r: Result<Evaluation, BadReply>) -> (String, bool) {
        match r {
            Err(b) => (b.error.to_string(), b.desynced),
            Ok(e) => panic!("expected a bad reply, got {e:?}"),
        }
    }

    #[test]
    fn request_keeps_types_and_order() {
        let mut p = Params::new();
        p.insert("num_hidden".into(), Value::Int(64));
        p.insert("gamma".into(), Value::Num(0.93));
        p.insert("lr".into(), Value::Num(1.0));
        p.insert("activation".into(), Value::Str("swish".into()));
        assert_eq!(
            request_line(7, &p, 3),
            "{\"id\":7,\"params\":{\"num_hidden\":64,\"gamma\":0.93,\"lr\":1.0,\
             \"activation\":\"swish\"},\"seed\":3}\n"
        );
    }

    #[test]
    fn good_reply_with_and_without_info() {
        assert_eq!(
            parse_reply("{\"id\": 4, \"y\": 183.2}\n", 4),
            Ok(Evaluation::value(183.2))
        );
        let e = parse_reply(r#"{"id":4,"y":-1,"info":{"returns":[1,2]}}"#, 4).unwrap();
        assert_eq!(e.y, -1.0);
        assert_eq!(e.info, Some(serde_json::json!({"returns": [1, 2]})));
    }

    /// Python writes the shortest repr of a float; the value must come back bit for bit (this
    /// needs serde_json's `float_roundtrip`: its default parser is sometimes 1 ulp off).
    #[test]
    fn values_arrive_bit_for_bit() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        for _ in 0..20_000 {
            let y: f64 = rng.random::<f64>() * 10f64.powi(rng.random_range(-8..8));
            let line = format!("{{\"id\": 1, \"y\": {y:?}}}");
            assert_eq!(
                parse_reply(&line, 1).map(|e| e.y.to_bits()),
                Ok(y.to_bits()),
                "{line}"
            );
        }
    }

    #[test]
    fn error_reply_keeps_the_program() {
        let (r, desynced) = reason(parse_reply(r#"{"id":2,"error":"diverged"}"#, 2));
        assert_eq!(r, "program reported an error: diverged");
        assert!(!desynced);
    }

    #[test]
    fn wrong_id_is_named_and_desyncs() {
        let bad = parse_reply(r#"{"id":3,"y":1.0}"#, 2).unwrap_err();
        assert_eq!(bad.error.to_string(), "reply to the wrong id");
        assert_eq!(bad.detail.as_deref(), Some("got id 3, expected 2"));
        assert!(bad.desynced);
        let (r, _) = reason(parse_reply(r#"{"y":1.0}"#, 2));
        assert!(r.contains("without an `id`"), "{r}");
    }

    #[test]
    fn garbage_is_quoted_and_truncated() {
        let line = format!("Epoch 1/10 {}\n", "=".repeat(500));
        let (r, desynced) = reason(parse_reply(&line, 1));
        assert!(r.starts_with("garbage on stdout (not a JSON line): \"Epoch 1/10 ==="));
        assert!(r.ends_with("…\""), "{r}");
        assert!(r.len() < 260, "{}", r.len());
        assert!(desynced);
        let (r, _) = reason(parse_reply("[1, 2]", 1));
        assert!(r.contains("a JSON reply object was expected"), "{r}");
    }

    #[test]
    fn quoted_lines_do_not_carry_the_request_id() {
        // The same torn reply to request 3 (first session) and request 1 (after a resume)
        // must give the same reason, or a resumed journal differs from an uninterrupted one.
        let (a, _) = reason(parse_reply("{\"id\": 3, \"y\": 1.5", 3));
        let (b, _) = reason(parse_reply("{\"id\": 1, \"y\": 1.5", 1));
        assert_eq!(a, b);
        assert!(a.contains("<id>"), "{a}");
        // Only the id member with the expected value is masked.
        assert_eq!(
            without_id(r#"{"id":31,"x":3,"id": 3}"#, 3),
            r#"{"id":31,"x":3,"id": <id>}"#
        );
    }

    #[test]
    fn a_number_beyond_f64_is_not_garbage() {
        let (r, desynced) = reason(parse_reply(r#"{"id": 2, "y": 1e400}"#, 2));
        assert!(r.contains("too large for a 64-bit float"), "{r}");
        assert!(!desynced);
        let (r, _) = reason(parse_reply(
            r#"{"id": 2, "y": 1.0, "info": {"big": -1e999}}"#,
            2,
        ));
        assert!(r.contains("too large"), "{r}");
    }

    #[test]
    fn nan_and_non_numeric_y() {
        let (r, desynced) = reason(parse_reply(r#"{"id": 1, "y": NaN}"#, 1));
        assert_eq!(r, "y is NaN; a finite number was expected");
        assert!(!desynced);
        let (r, _) = reason(parse_reply(r#"{"id": 1, "y": -Infinity}"#, 1));
        assert_eq!(r, "y is infinite; a finite number was expected");
        let (r, _) = reason(parse_reply(r#"{"id": 1, "y": null}"#, 1));
        assert!(r.starts_with("y is null"), "{r}");
        let (r, _) = reason(parse_reply(r#"{"id": 1, "y": "12.5"}"#, 1));
        assert_eq!(r, "y is not a number: \"\\\"12.5\\\"\"");
        let (r, _) = reason(parse_reply(r#"{"id": 1}"#, 1));
        assert_eq!(r, "reply has neither `y` nor `error`");
        // NaN reply to another request is still a wrong reply, not a NaN.
        let (_, desynced) = reason(parse_reply(r#"{"id": 9, "y": NaN}"#, 1));
        assert!(desynced);
    }
}
