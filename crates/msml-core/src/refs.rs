//! Reference syntax (docs §3.3): `${id}` and `${id.port}` as whole values, and interpolation of references inside
//! string values (`"${a.out}_x.vtk"`). Parsing is strict; a malformed value yields the character index of the
//! problem so the diagnostic points at the exact column.

/// One reference `${id}` / `${id.port}`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RefName {
    /// Task, variable or scene-output id.
    pub id: String,
    /// Output port, if given.
    pub port: Option<String>,
    /// Character index of the `$` in the value.
    pub at: usize,
}

/// A piece of an interpolated value.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Part {
    /// Literal text.
    Text(String),
    /// A reference.
    Ref(RefName),
}

/// What a written value means.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RefExpr {
    /// No reference at all: a constant.
    Const(String),
    /// Exactly one reference and nothing else.
    Ref(RefName),
    /// Text and references mixed.
    Interp(Vec<Part>),
}

/// A malformed reference: message and the character index it points at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RefError {
    /// One-line message.
    pub message: String,
    /// Character index in the value.
    pub at: usize,
}

fn is_id_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

/// Parse a value. Rules: ids and ports are `[A-Za-z0-9_-]+`; at most one `.`; no whitespace inside braces; a whole
/// reference with leading or trailing whitespace is an error (upstream silently dropped it); two references
/// without text between them are an error (their concatenation is almost always a typo).
pub fn parse_value(value: &str) -> Result<RefExpr, RefError> {
    let chars: Vec<char> = value.chars().collect();
    if !value.contains("${") {
        if let Some(i) = chars.iter().position(|&c| c == '}') {
            // A stray `}` is harmless in a plain string, except right after a `$`-less id-looking reference.
            if value.contains('{') || value.contains('$') {
                return Err(RefError { message: "unbalanced `}` in value".into(), at: i });
            }
        }
        return Ok(RefExpr::Const(value.to_string()));
    }
    let mut parts: Vec<Part> = Vec::new();
    let mut text = String::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '$' && chars.get(i + 1) == Some(&'{') {
            let start = i;
            let mut j = i + 2;
            let mut id = String::new();
            let mut port: Option<String> = None;
            loop {
                let Some(&d) = chars.get(j) else {
                    return Err(RefError { message: "reference `${` is never closed with `}`".into(), at: start });
                };
                if d == '}' {
                    break;
                }
                if d == '.' {
                    if port.is_some() {
                        return Err(RefError {
                            message: "a reference has at most one `.`: `${id}` or `${id.port}`".into(),
                            at: j,
                        });
                    }
                    if id.is_empty() {
                        return Err(RefError { message: "reference has an empty id before `.`".into(), at: j });
                    }
                    port = Some(String::new());
                } else if is_id_char(d) {
                    match port.as_mut() {
                        Some(p) => p.push(d),
                        None => id.push(d),
                    }
                } else if d.is_whitespace() {
                    return Err(RefError { message: "whitespace inside a reference".into(), at: j });
                } else if d == '$' || d == '{' {
                    return Err(RefError { message: "nested or unclosed reference".into(), at: j });
                } else {
                    return Err(RefError { message: format!("character `{d}` is not allowed in a reference"), at: j });
                }
                j += 1;
            }
            if id.is_empty() {
                return Err(RefError { message: "empty reference `${}`".into(), at: start });
            }
            if port.as_deref() == Some("") {
                return Err(RefError { message: "reference has an empty port after `.`".into(), at: j });
            }
            if !text.is_empty() {
                parts.push(Part::Text(std::mem::take(&mut text)));
            } else if matches!(parts.last(), Some(Part::Ref(_))) {
                return Err(RefError { message: "two references without text between them".into(), at: start });
            }
            parts.push(Part::Ref(RefName { id, port, at: start }));
            i = j + 1;
        } else if c == '}' {
            return Err(RefError { message: "unbalanced `}` in value".into(), at: i });
        } else {
            text.push(c);
            i += 1;
        }
    }
    if !text.is_empty() {
        parts.push(Part::Text(text));
    }
    // A single reference padded only with whitespace is a typo, not an interpolation.
    let refs = parts.iter().filter(|p| matches!(p, Part::Ref(_))).count();
    if refs == 1 {
        let texts: Vec<&String> =
            parts.iter().filter_map(|p| if let Part::Text(t) = p { Some(t) } else { None }).collect();
        if !texts.is_empty() && texts.iter().all(|t| t.trim().is_empty()) {
            let at = match &parts[0] {
                Part::Text(_) => 0,
                _ => chars.len() - chars.iter().rev().take_while(|c| c.is_whitespace()).count(),
            };
            return Err(RefError {
                message: "whitespace around a reference (it would be silently dropped)".into(),
                at,
            });
        }
    }
    if parts.len() == 1 {
        if let Part::Ref(r) = &parts[0] {
            return Ok(RefExpr::Ref(r.clone()));
        }
    }
    Ok(RefExpr::Interp(parts))
}

/// `forStep` values: `${name}` or a bare `name` → the step name.
pub fn parse_step_name(value: &str) -> Result<String, RefError> {
    match parse_value(value)? {
        RefExpr::Ref(r) if r.port.is_none() => Ok(r.id),
        RefExpr::Const(s) if !s.trim().is_empty() && s.trim() == s && s.chars().all(is_id_char) => Ok(s),
        _ => Err(RefError { message: "forStep must be `${stepName}` or a step name".into(), at: 0 }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(id: &str, port: Option<&str>, at: usize) -> RefName {
        RefName { id: id.into(), port: port.map(Into::into), at }
    }

    #[test]
    fn whole_references() {
        assert_eq!(parse_value("${abc}").unwrap(), RefExpr::Ref(r("abc", None, 0)));
        assert_eq!(parse_value("${abc.def}").unwrap(), RefExpr::Ref(r("abc", Some("def"), 0)));
        assert_eq!(parse_value("plain 1 2").unwrap(), RefExpr::Const("plain 1 2".into()));
    }

    #[test]
    fn interpolation() {
        assert_eq!(
            parse_value("${a.out}_x.vtk").unwrap(),
            RefExpr::Interp(vec![Part::Ref(r("a", Some("out"), 0)), Part::Text("_x.vtk".into())])
        );
        assert_eq!(
            parse_value("x${a}").unwrap(),
            RefExpr::Interp(vec![Part::Text("x".into()), Part::Ref(r("a", None, 1))])
        );
    }

    #[test]
    fn malformed_point_at_the_column() {
        let at = |v: &str| parse_value(v).unwrap_err().at;
        assert_eq!(at("${a} "), 4);
        assert_eq!(at(" ${a}"), 0);
        assert_eq!(at("${a.b.c}"), 5);
        assert_eq!(at("${ a }"), 2);
        assert_eq!(at("${a}${b}"), 4);
        assert_eq!(at("x${a"), 1);
        assert_eq!(at("${a}}"), 4);
        assert_eq!(at("${}"), 0);
        assert_eq!(at("${a.}"), 4);
        assert_eq!(at("${a/b}"), 3);
    }

    #[test]
    fn step_names() {
        assert_eq!(parse_step_name("${s1}").unwrap(), "s1");
        assert_eq!(parse_step_name("s1").unwrap(), "s1");
        assert!(parse_step_name("${s1.x}").is_err());
        assert!(parse_step_name("a b").is_err());
    }
}
