//! A minimal element tree over quick-xml that keeps 1-based line/column positions, for the HiFlow3 files.

use quick_xml::events::Event;
use quick_xml::Reader;

/// An element with its text and children.
#[derive(Debug, Clone, Default)]
pub struct Node {
    /// Tag name.
    pub name: String,
    /// Concatenated text content (trimmed).
    pub text: String,
    /// Child elements.
    pub children: Vec<Node>,
    /// 1-based line of the start tag.
    pub line: u32,
    /// 1-based column of the start tag.
    pub column: u32,
}

impl Node {
    /// The first child called `name`.
    pub fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }
}

/// Byte offset → (line, column), both 1-based.
pub fn line_col(src: &[u8], pos: usize) -> (u32, u32) {
    let pos = pos.min(src.len());
    let before = &src[..pos];
    let line = before.iter().filter(|&&b| b == b'\n').count() as u32 + 1;
    let col = match before.iter().rposition(|&b| b == b'\n') {
        Some(i) => pos - i,
        None => pos + 1,
    } as u32;
    (line, col)
}

/// Parse a document into its root element. Errors carry (line, column, message).
pub fn parse(src: &[u8]) -> Result<Node, (u32, u32, String)> {
    let mut reader = Reader::from_reader(src);
    let mut stack: Vec<Node> = Vec::new();
    let mut root: Option<Node> = None;
    loop {
        let before = reader.buffer_position() as usize;
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                let (line, column) = line_col(src, before + leading_ws(&src[before..]));
                stack.push(Node { name: e.name().0.to_string(), line, column, ..Default::default() });
            }
            Ok(Event::Empty(e)) => {
                let (line, column) = line_col(src, before + leading_ws(&src[before..]));
                let n = Node { name: e.name().0.to_string(), line, column, ..Default::default() };
                match stack.last_mut() {
                    Some(p) => p.children.push(n),
                    None => root = Some(n),
                }
            }
            Ok(Event::Text(t)) => {
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&t);
                }
            }
            Ok(Event::CData(t)) => {
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&t);
                }
            }
            Ok(Event::GeneralRef(r)) => {
                if let Some(top) = stack.last_mut() {
                    let name: &str = &r;
                    let ch = match name {
                        "amp" => Some('&'),
                        "lt" => Some('<'),
                        "gt" => Some('>'),
                        "quot" => Some('"'),
                        "apos" => Some('\''),
                        n if n.starts_with("#x") => u32::from_str_radix(&n[2..], 16).ok().and_then(char::from_u32),
                        n if n.starts_with('#') => n[1..].parse().ok().and_then(char::from_u32),
                        _ => None,
                    };
                    match ch {
                        Some(c) => top.text.push(c),
                        None => {
                            let (l, c) = line_col(src, before);
                            return Err((l, c, format!("unknown entity &{name};")));
                        }
                    }
                }
            }
            Ok(Event::End(_)) => {
                let mut n = stack.pop().ok_or_else(|| {
                    let (l, c) = line_col(src, before);
                    (l, c, "unexpected end tag".to_string())
                })?;
                n.text = n.text.trim().to_string();
                match stack.last_mut() {
                    Some(p) => p.children.push(n),
                    None => root = Some(n),
                }
            }
            Ok(Event::Eof) => break,
            Ok(_) => {}
            Err(e) => {
                let (l, c) = line_col(src, reader.error_position() as usize);
                return Err((l, c, e.to_string()));
            }
        }
    }
    if let Some(open) = stack.last() {
        return Err((open.line, open.column, format!("element <{}> is not closed", open.name)));
    }
    root.ok_or((1, 1, "empty document".to_string()))
}

fn leading_ws(s: &[u8]) -> usize {
    s.iter().take_while(|b| b.is_ascii_whitespace()).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_and_text() {
        let src = b"<Param>\n  <A>1.5</A> <!-- c -->\n  <B><C> x &amp; y </C></B>\n</Param>\n";
        let root = parse(src).unwrap();
        assert_eq!(root.name, "Param");
        let a = root.child("A").unwrap();
        assert_eq!((a.text.as_str(), a.line, a.column), ("1.5", 2, 3));
        assert_eq!(root.child("B").unwrap().child("C").unwrap().text, "x & y");
        let e = parse(b"<Param>\n <A>1</B>\n</Param>").unwrap_err();
        assert_eq!(e.0, 2, "{e:?}");
        assert!(parse(b"<Param><A>").is_err());
    }
}
