//! Reading JSON that nests deeply but legitimately: a Blockly workspace saves a stack of blocks as blocks inside
//! blocks (`next` → `block` → `next` …), two levels a block, so a student's 70-block program is deeper than
//! `serde_json`'s default limit of 128 and was refused. Here the depth is measured first without recursion and
//! bounded by [`MAX_DEPTH`], then the text is parsed with the recursion limit off — deep enough for any program a
//! student writes, shallow enough for a worker thread's stack.

use serde::de::DeserializeOwned;

/// The deepest nesting accepted: 500 blocks in one stack.
pub const MAX_DEPTH: usize = 1000;

/// What is wrong with a JSON text: its syntax (or its depth), or its data.
#[derive(Debug)]
pub enum JsonProblem {
    /// Not JSON, or nested deeper than [`MAX_DEPTH`].
    Syntax(String),
    /// JSON, but not the shape asked for.
    Data(String),
}

impl std::fmt::Display for JsonProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Syntax(message) | Self::Data(message) => f.write_str(message),
        }
    }
}

/// How deeply `text` nests its arrays and objects (strings and escapes skipped), without recursion.
pub fn depth(text: &[u8]) -> usize {
    let (mut depth, mut deepest, mut in_string, mut escaped) = (0usize, 0usize, false, false);
    for &byte in text {
        if in_string {
            match (escaped, byte) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_string = false,
                _ => {}
            }
            continue;
        }
        match byte {
            b'"' => in_string = true,
            b'{' | b'[' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            b'}' | b']' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    deepest
}

/// Parses `text` as a `T`, allowing nesting up to [`MAX_DEPTH`].
pub fn from_slice<T: DeserializeOwned>(text: &[u8]) -> Result<T, JsonProblem> {
    let deepest = depth(text);
    if deepest > MAX_DEPTH {
        return Err(JsonProblem::Syntax(format!(
            "the JSON nests {deepest} levels deep; at most {MAX_DEPTH} are read (a stack of at most {} blocks)",
            MAX_DEPTH / 2
        )));
    }
    let mut deserializer = serde_json::Deserializer::from_slice(text);
    deserializer.disable_recursion_limit();
    // The path of a wrong field is part of the message (`python: invalid type: integer…`).
    let value = serde_path_to_error::deserialize(&mut deserializer).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        match inner.classify() {
            serde_json::error::Category::Data if path != "." => JsonProblem::Data(format!("{path}: {inner}")),
            serde_json::error::Category::Data => JsonProblem::Data(inner.to_string()),
            _ => JsonProblem::Syntax(inner.to_string()),
        }
    })?;
    deserializer.end().map_err(|e| JsonProblem::Syntax(e.to_string()))?;
    Ok(value)
}

/// [`from_slice`] for a string.
pub fn from_str<T: DeserializeOwned>(text: &str) -> Result<T, JsonProblem> {
    from_slice(text.as_bytes())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn stack_of(blocks: usize) -> String {
        let mut text = String::from("{\"type\":\"robot_stop\",\"id\":\"last\"}");
        for i in 0..blocks {
            text = format!("{{\"type\":\"robot_stop\",\"id\":\"b{i}\",\"next\":{{\"block\":{text}}}}}");
        }
        format!("{{\"blocks\":{{\"languageVersion\":0,\"blocks\":[{text}]}}}}")
    }

    #[test]
    fn a_long_stack_of_blocks_is_read_on_a_small_stack() {
        let text = stack_of(490);
        assert!(depth(text.as_bytes()) > 900);
        // A thread with half the stack of a tokio worker reads (and drops) it.
        let parsed = std::thread::Builder::new()
            .stack_size(1 << 20)
            .spawn(move || from_str::<serde_json::Value>(&text).map(|v| crate::blocks::count(&v)).unwrap())
            .unwrap()
            .join()
            .unwrap();
        assert_eq!(parsed, 491);
    }

    #[test]
    fn deeper_than_the_limit_is_refused_with_a_reason() {
        let problem = from_str::<serde_json::Value>(&"[".repeat(100_000)).unwrap_err();
        assert!(matches!(problem, JsonProblem::Syntax(ref m) if m.contains("levels deep")), "{problem}");
        assert!(matches!(from_str::<u32>("\"x\"").unwrap_err(), JsonProblem::Data(_)));
        assert!(matches!(from_str::<u32>("1 2").unwrap_err(), JsonProblem::Syntax(_)));
        assert_eq!(depth(br#"{"a": "[[[[", "b": "\"{"}"#), 1, "brackets in strings do not count");
    }

    /// Bounded fuzzing (issue 20): random runs of brackets, quotes, escapes and values, up to 6 000 deep, on a
    /// 1 MiB stack: every one is read or refused with a reason, none overflows.
    #[test]
    fn random_json_is_read_or_refused_never_overflows() {
        let pieces = ["[", "]", "{", "}", "\"", "\\", ":", ",", "1", "\"a\":", "[[[[[[[[", "{\"k\":["];
        let texts = crate::fuzz::random_texts(&pieces, 400, 1500, 0x9E37_79B9_7F4A_7C15);
        std::thread::Builder::new()
            .stack_size(1 << 20)
            .spawn(move || {
                for text in &texts {
                    let _ = from_str::<serde_json::Value>(text);
                }
            })
            .unwrap()
            .join()
            .unwrap();
    }
}
