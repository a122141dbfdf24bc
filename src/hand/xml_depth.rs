//! The element nesting depth of an XML text, measured before it is parsed.
//!
//! A hostile document of tens of thousands of nested elements must be refused before any
//! parser walks it. This scan is linear and allocation-free: it skips comments, CDATA
//! sections, processing instructions and the DOCTYPE (with its internal subset), reads each
//! tag to its `>` outside quoted attribute values, and counts start tags up and end tags
//! down (self-closing ones leave the depth as it was). On malformed text it only has to be
//! conservative: the parser that runs after it reports the real error.

/// The first line (1-based) where the nesting depth exceeds `max`, or `None`.
pub(crate) fn too_deep(text: &str, max: usize) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut line = 1usize;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b'<' => {
                let rest = &bytes[i..];
                let end = if rest.starts_with(b"<!--") {
                    find(bytes, i + 4, b"-->").map(|e| e + 3)
                } else if rest.starts_with(b"<![CDATA[") {
                    find(bytes, i + 9, b"]]>").map(|e| e + 3)
                } else if rest.starts_with(b"<?") {
                    find(bytes, i + 2, b"?>").map(|e| e + 2)
                } else if rest.starts_with(b"<!") {
                    declaration_end(bytes, i + 2)
                } else {
                    let close = rest.get(1) == Some(&b'/');
                    let end = tag_end(bytes, i + 1);
                    let self_closing = end.is_some_and(|e| e >= 2 && bytes[e - 2] == b'/');
                    if close {
                        depth = depth.saturating_sub(1);
                    } else if !self_closing {
                        depth += 1;
                        if depth > max {
                            return Some(line);
                        }
                    }
                    end
                };
                // Unterminated: the parser reports it.
                let end = end.unwrap_or(bytes.len());
                line += bytes[i..end].iter().filter(|&&b| b == b'\n').count();
                i = end;
            }
            _ => i += 1,
        }
    }
    None
}

/// Index just past the first `needle` at or after `from`.
fn find(bytes: &[u8], from: usize, needle: &[u8]) -> Option<usize> {
    bytes
        .get(from..)?
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|p| from + p)
}

/// Index just past the `>` closing a tag that starts before `from`, skipping quoted values.
fn tag_end(bytes: &[u8], from: usize) -> Option<usize> {
    let mut quote: Option<u8> = None;
    for (k, &b) in bytes.iter().enumerate().skip(from) {
        match quote {
            Some(q) if b == q => quote = None,
            Some(_) => {}
            None if b == b'"' || b == b'\'' => quote = Some(b),
            None if b == b'>' => return Some(k + 1),
            None => {}
        }
    }
    None
}

/// Index just past a `<!...>` declaration (DOCTYPE, ENTITY) whose `[...]` subset may hold
/// further declarations and comments.
fn declaration_end(bytes: &[u8], from: usize) -> Option<usize> {
    let mut brackets = 0usize;
    let mut quote: Option<u8> = None;
    let mut k = from;
    while k < bytes.len() {
        let b = bytes[k];
        match quote {
            Some(q) if b == q => quote = None,
            Some(_) => {}
            None => match b {
                b'"' | b'\'' => quote = Some(b),
                b'[' => brackets += 1,
                b']' => brackets = brackets.saturating_sub(1),
                b'<' if bytes[k..].starts_with(b"<!--") => {
                    k = find(bytes, k + 4, b"-->")? + 3;
                    continue;
                }
                b'>' if brackets == 0 => return Some(k + 1),
                _ => {}
            },
        }
        k += 1;
    }
    None
}
