//! STL, ascii and binary. Reading welds vertices with bit-identical coordinates (STL stores every triangle
//! corner separately); points are numbered in order of first appearance, so the result is deterministic.
//! Writing stores triangles only (STL has no lines, vertices or data arrays) with per-facet normals.

use std::collections::HashMap;
use std::path::Path;

use super::binary::fmt_f32;
use super::error::line_of;
use super::{Encoding, GeomError, WriteOptions};
use crate::model::*;

struct Welder {
    map: HashMap<[u32; 3], u32>,
    points: Vec<P3>,
}

impl Welder {
    fn add(&mut self, p: [f32; 3]) -> u32 {
        // Key on the bit patterns; +0.0 and -0.0 are the same point.
        let key = p.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
        let next = self.points.len() as u32;
        *self.map.entry(key).or_insert_with(|| {
            self.points.push(P3::new(p[0] as f64, p[1] as f64, p[2] as f64));
            next
        })
    }
}

/// Read an STL file from memory (binary when the size matches the triangle count, ascii otherwise).
pub(crate) fn read_bytes(path: &Path, b: &[u8]) -> Result<Dataset, GeomError> {
    let mut w = Welder { map: HashMap::new(), points: Vec::new() };
    let mut tris = Vec::new();
    let is_binary = b.len() >= 84 && {
        let n = u32::from_le_bytes([b[80], b[81], b[82], b[83]]) as u64;
        b.len() as u64 == 84 + 50 * n
    };
    if is_binary {
        let n = (b.len() - 84) / 50;
        tris.reserve(n);
        for i in 0..n {
            let r = &b[84 + 50 * i..84 + 50 * i + 50];
            let f = |k: usize| f32::from_le_bytes([r[k], r[k + 1], r[k + 2], r[k + 3]]);
            let v = |j: usize| [f(12 + 12 * j), f(16 + 12 * j), f(20 + 12 * j)];
            tris.push([w.add(v(0)), w.add(v(1)), w.add(v(2))]);
        }
    } else {
        let text_start = b.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(b.len());
        if !b[text_start..].starts_with(b"solid") {
            return Err(if b.len() >= 84 {
                let n = u32::from_le_bytes([b[80], b[81], b[82], b[83]]) as u64;
                GeomError::ArraySize {
                    path: path.to_path_buf(),
                    array: "binary STL triangles".into(),
                    expected: (n * 50 + 84) as usize,
                    found: b.len(),
                }
            } else {
                GeomError::Parse {
                    path: path.to_path_buf(),
                    line: Some(1),
                    msg: "neither an ascii STL ('solid') nor a binary STL (file shorter than 84 bytes)".into(),
                }
            });
        }
        let mut pos = 0usize;
        let mut corner: Vec<u32> = Vec::with_capacity(3);
        let mut in_loop = false;
        let next = |pos: &mut usize| -> Option<(usize, &[u8])> {
            while *pos < b.len() && b[*pos].is_ascii_whitespace() {
                *pos += 1;
            }
            if *pos >= b.len() {
                return None;
            }
            let s = *pos;
            while *pos < b.len() && !b[*pos].is_ascii_whitespace() {
                *pos += 1;
            }
            Some((s, &b[s..*pos]))
        };
        let err =
            |at: usize, msg: String| GeomError::Parse { path: path.to_path_buf(), line: Some(line_of(b, at)), msg };
        while let Some((at, tok)) = next(&mut pos) {
            match tok {
                b"vertex" => {
                    if !in_loop {
                        return Err(err(at, "'vertex' outside 'outer loop'".into()));
                    }
                    let mut p = [0f32; 3];
                    for c in &mut p {
                        let (a, t) = next(&mut pos).ok_or_else(|| GeomError::Truncated {
                            path: path.to_path_buf(),
                            msg: "vertex coordinates missing at end of file".into(),
                        })?;
                        *c = std::str::from_utf8(t).ok().and_then(|s| s.parse::<f32>().ok()).ok_or_else(|| {
                            err(a, format!("vertex coordinate '{}' is not a number", String::from_utf8_lossy(t)))
                        })?;
                    }
                    corner.push(w.add(p));
                }
                b"outer" => {
                    in_loop = true;
                    corner.clear();
                }
                b"endloop" => {
                    if corner.len() != 3 {
                        return Err(err(
                            at,
                            format!("facet with {} vertices (STL facets are triangles)", corner.len()),
                        ));
                    }
                    tris.push([corner[0], corner[1], corner[2]]);
                    in_loop = false;
                }
                b"solid" | b"endsolid" => {
                    // The rest of the line is the solid's name.
                    while pos < b.len() && b[pos] != b'\n' {
                        pos += 1;
                    }
                }
                b"facet" | b"normal" | b"loop" | b"endfacet" => {}
                _ => {
                    // Normal components follow `normal`; anything else numeric is part of that line.
                    if std::str::from_utf8(tok).ok().and_then(|s| s.parse::<f32>().ok()).is_none() {
                        return Err(err(
                            at,
                            format!("unexpected token '{}'", String::from_utf8_lossy(&tok[..tok.len().min(40)])),
                        ));
                    }
                }
            }
        }
        if in_loop {
            return Err(GeomError::Truncated { path: path.to_path_buf(), msg: "file ends inside a facet".into() });
        }
    }
    Ok(Dataset::PolyData(TriSurface {
        points: w.points,
        triangles: tris,
        coord_type: CoordType::Float32,
        ..Default::default()
    }))
}

fn normal(a: &P3, b: &P3, c: &P3) -> [f32; 3] {
    let n = (b - a).cross(&(c - a));
    let l = n.norm();
    if l > 0.0 && l.is_finite() {
        [(n.x / l) as f32, (n.y / l) as f32, (n.z / l) as f32]
    } else {
        [0.0; 3]
    }
}

/// Serialise the triangles of `s` as STL (ascii when `opts.encoding` is [`Encoding::Ascii`]).
pub(crate) fn bytes(s: &TriSurface, opts: &WriteOptions, path: &Path) -> Result<Vec<u8>, GeomError> {
    for (i, t) in s.triangles.iter().enumerate() {
        if let Some(&p) = t.iter().find(|&&p| p as usize >= s.points.len()) {
            return Err(GeomError::InvalidData {
                path: path.to_path_buf(),
                msg: format!("triangle {i} refers to point {p}, but there are only {} points", s.points.len()),
            });
        }
    }
    let mut out = Vec::new();
    if opts.encoding == Encoding::Ascii {
        out.extend_from_slice(b"solid msml\n");
        for t in &s.triangles {
            let [a, b, c] = t.map(|i| s.points[i as usize]);
            let n = normal(&a, &b, &c);
            out.extend_from_slice(
                format!("facet normal {} {} {}\n  outer loop\n", fmt_f32(n[0]), fmt_f32(n[1]), fmt_f32(n[2]))
                    .as_bytes(),
            );
            for p in [a, b, c] {
                out.extend_from_slice(
                    format!("    vertex {} {} {}\n", fmt_f32(p.x as f32), fmt_f32(p.y as f32), fmt_f32(p.z as f32))
                        .as_bytes(),
                );
            }
            out.extend_from_slice(b"  endloop\nendfacet\n");
        }
        out.extend_from_slice(b"endsolid msml\n");
    } else {
        let mut h = [b' '; 80];
        h[..19].copy_from_slice(b"msml binary STL    ");
        out.extend_from_slice(&h);
        out.extend_from_slice(&(s.triangles.len() as u32).to_le_bytes());
        for t in &s.triangles {
            let [a, b, c] = t.map(|i| s.points[i as usize]);
            for v in normal(&a, &b, &c) {
                out.extend_from_slice(&v.to_le_bytes());
            }
            for p in [a, b, c] {
                for v in [p.x as f32, p.y as f32, p.z as f32] {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
            out.extend_from_slice(&[0, 0]);
        }
    }
    Ok(out)
}
