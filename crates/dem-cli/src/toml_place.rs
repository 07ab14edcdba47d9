//! Where a key lies in a TOML text: byte offset → line and column, offset →
//! key path (`materials[0].young_pa`), and key path → span. Scene files and
//! case configs both point their errors at the line with these.

use std::ops::Range;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Seg {
    Key(String),
    Index(usize),
}

/// `a.b[2].c` from its segments.
pub(crate) fn path_string(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// What a byte offset falls on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Hit {
    /// The span is on a key.
    Key,
    /// The span is on a (scalar or array) value.
    Value,
    /// The span is on a table (e.g. an `[[particles]]` header).
    Container,
}

/// 1-based line and column (in characters) of byte offset `pos`.
pub(crate) fn line_column(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = &text[..pos];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..pos].chars().count() + 1;
    (line, column)
}

/// The byte range covered by a value and everything nested in it (an
/// `[[array]]` element's own span is only its header).
fn extent(v: &Spanned<DeValue<'_>>) -> Range<usize> {
    let mut r = v.span();
    let mut grow = |o: Range<usize>| {
        r.start = r.start.min(o.start);
        r.end = r.end.max(o.end);
    };
    match v.get_ref() {
        DeValue::Table(t) => {
            for (k, x) in t.iter() {
                grow(k.span());
                grow(extent(x));
            }
        }
        DeValue::Array(a) => {
            for x in a.iter() {
                grow(extent(x));
            }
        }
        _ => {}
    }
    r
}

/// The key path to the item at byte offset `pos` (pushed onto `path`), what
/// the offset falls on, and the span of the value it falls on.
pub(crate) fn locate_in_table(t: &DeTable<'_>, pos: usize, path: &mut Vec<Seg>) -> (Hit, Option<Range<usize>>) {
    for (k, _) in t.iter() {
        if k.span().contains(&pos) {
            path.push(Seg::Key(k.get_ref().to_string()));
            return (Hit::Key, Some(k.span()));
        }
    }
    let best =
        t.iter().map(|(k, v)| (k, v, extent(v))).filter(|(_, _, e)| e.contains(&pos)).min_by_key(|(_, _, e)| e.len());
    match best {
        None => (Hit::Container, None),
        Some((k, v, _)) => {
            path.push(Seg::Key(k.get_ref().to_string()));
            locate_in_value(v, pos, path)
        }
    }
}

fn locate_in_value(v: &Spanned<DeValue<'_>>, pos: usize, path: &mut Vec<Seg>) -> (Hit, Option<Range<usize>>) {
    match v.get_ref() {
        DeValue::Table(t) => locate_in_table(t, pos, path),
        DeValue::Array(a) => {
            let best = a
                .iter()
                .enumerate()
                .map(|(i, x)| (i, x, extent(x)))
                .filter(|(_, _, e)| e.contains(&pos))
                .min_by_key(|(_, _, e)| e.len());
            match best {
                Some((i, x, _)) => {
                    path.push(Seg::Index(i));
                    locate_in_value(x, pos, path)
                }
                None => (Hit::Value, Some(v.span())),
            }
        }
        _ => (Hit::Value, Some(v.span())),
    }
}

/// Parse `a.b[2].c` into segments.
pub(crate) fn parse_path(path: &str) -> Vec<Seg> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        let key_end = rest.find('[').unwrap_or(rest.len());
        if key_end > 0 {
            segs.push(Seg::Key(rest[..key_end].to_string()));
        }
        rest = &rest[key_end..];
        while let Some(stripped) = rest.strip_prefix('[') {
            let Some(close) = stripped.find(']') else {
                break;
            };
            if let Ok(i) = stripped[..close].parse() {
                segs.push(Seg::Index(i));
            }
            rest = &stripped[close + 1..];
        }
    }
    segs
}

/// Span of the deepest existing item along `segs` (a key's span for a key,
/// an element's span for an array index).
pub(crate) fn find_span(doc: &DeTable<'_>, segs: &[Seg]) -> Option<Range<usize>> {
    let mut found = None;
    let mut table = Some(doc);
    let mut value: Option<&Spanned<DeValue<'_>>> = None;
    for seg in segs {
        match seg {
            Seg::Key(k) => {
                let t = table?;
                let (key, v) = t.iter().find(|(key, _)| key.get_ref() == k)?;
                found = Some(key.span());
                value = Some(v);
            }
            Seg::Index(i) => {
                let DeValue::Array(a) = value?.get_ref() else {
                    return found;
                };
                let v = a.get(*i)?;
                found = Some(v.span());
                value = Some(v);
            }
        }
        table = match value.map(Spanned::get_ref) {
            Some(DeValue::Table(t)) => Some(t),
            _ => None,
        };
    }
    found
}

/// The span of the longest prefix of `path` (`a.b[2].c`) that `doc` holds.
pub(crate) fn span_of_path(doc: &DeTable<'_>, path: &str) -> Option<Range<usize>> {
    let segs = parse_path(path);
    (1..=segs.len()).rev().find_map(|n| find_span(doc, &segs[..n]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_paths_and_lines_agree() {
        let text = "seed = 1\n[material]\nname = \"a\"\nyoung_pa = 5.0\n";
        let doc = DeTable::parse(text).unwrap();
        let at = text.find("5.0").unwrap();
        let mut segs = Vec::new();
        let (hit, _) = locate_in_table(doc.get_ref(), at, &mut segs);
        assert_eq!((hit, path_string(&segs).as_str()), (Hit::Value, "material.young_pa"));
        let span = span_of_path(doc.get_ref(), "material.young_pa").unwrap();
        assert_eq!(line_column(text, span.start), (4, 1));
        // A key the file lacks points at its deepest existing parent.
        let span = span_of_path(doc.get_ref(), "material.friction").unwrap();
        assert_eq!(line_column(text, span.start), (2, 2));
    }
}
