//! Legacy VTK `.vtk` files: ascii and binary (big-endian), `POLYDATA`, `UNSTRUCTURED_GRID` and
//! `STRUCTURED_POINTS`, with `SCALARS`, `VECTORS`, `NORMALS`, `TENSORS`, `COLOR_SCALARS`, `TEXTURE_COORDINATES`
//! and `FIELD` attribute data. Reads both the classic cell layout (`CELLS n size` with counts, versions ≤ 4.2)
//! and the 5.1 layout (`OFFSETS`/`CONNECTIVITY`). Writes version 4.2 with the classic type names, the one
//! combination that both VTK's reader and meshio read for every scalar type (VTK 9.7 rejects `vtktypeint32` in
//! attribute data, meshio's 5.1 reader rejects `unsigned_char`, `short` …). Connectivity must fit Int32.

use std::path::Path;

use super::binary::{self, fmt_f64};
use super::error::line_of;
use super::{Encoding, GeomError, WriteOptions};
use crate::model::*;

struct Lex<'a> {
    b: &'a [u8],
    pos: usize,
    path: &'a Path,
    binary: bool,
}

impl<'a> Lex<'a> {
    fn err(&self, msg: impl Into<String>) -> GeomError {
        GeomError::Parse { path: self.path.to_path_buf(), line: Some(line_of(self.b, self.pos)), msg: msg.into() }
    }
    fn err_at(&self, pos: usize, msg: impl Into<String>) -> GeomError {
        GeomError::Parse { path: self.path.to_path_buf(), line: Some(line_of(self.b, pos)), msg: msg.into() }
    }
    fn skip_ws(&mut self) {
        while self.pos < self.b.len() && self.b[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }
    fn peek_word(&mut self) -> Option<&'a [u8]> {
        let save = self.pos;
        let w = self.word();
        self.pos = save;
        w
    }
    fn word(&mut self) -> Option<&'a [u8]> {
        self.skip_ws();
        if self.pos >= self.b.len() {
            return None;
        }
        let s = self.pos;
        while self.pos < self.b.len() && !self.b[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        Some(&self.b[s..self.pos])
    }
    fn need_word(&mut self, what: &str) -> Result<String, GeomError> {
        match self.word() {
            Some(w) => Ok(String::from_utf8_lossy(w).into_owned()),
            None => Err(GeomError::Truncated { path: self.path.to_path_buf(), msg: format!("expected {what}") }),
        }
    }
    fn count(&mut self, what: &str) -> Result<usize, GeomError> {
        let p = self.pos;
        let w = self.need_word(what)?;
        w.parse::<usize>().map_err(|_| self.err_at(p + 1, format!("{what}: '{w}' is not a count")))
    }
    fn float(&mut self, what: &str) -> Result<f64, GeomError> {
        let p = self.pos;
        let w = self.need_word(what)?;
        w.parse::<f64>().map_err(|_| self.err_at(p + 1, format!("{what}: '{w}' is not a number")))
    }
    /// The rest of the current line (without the newline), consuming it.
    fn rest_of_line(&mut self) -> &'a [u8] {
        let s = self.pos;
        while self.pos < self.b.len() && self.b[self.pos] != b'\n' {
            self.pos += 1;
        }
        let l = &self.b[s..self.pos];
        if self.pos < self.b.len() {
            self.pos += 1;
        }
        l
    }
    /// `n` values of type `t`: ascii tokens, or big-endian binary starting on the line after the keyword line.
    fn values(&mut self, n: usize, t: ScalarType, what: &str) -> Result<ArrayValues, GeomError> {
        if self.binary {
            // Binary data begins after the newline that ends the keyword line.
            let _ = self.rest_of_line();
            let nbytes = n.checked_mul(t.size()).ok_or_else(|| self.err(format!("{what}: count {n} too large")))?;
            if self.b.len() - self.pos < nbytes {
                return Err(GeomError::Truncated {
                    path: self.path.to_path_buf(),
                    msg: format!("{what}: needs {nbytes} bytes of binary data, {} left", self.b.len() - self.pos),
                });
            }
            let v = binary::values_from_bytes(&self.b[self.pos..self.pos + nbytes], t, true);
            self.pos += nbytes;
            Ok(v)
        } else {
            let start = self.pos;
            // Find the end of the n-th token without allocating, then parse that span.
            let mut k = 0;
            let mut p = self.pos;
            while k < n {
                while p < self.b.len() && self.b[p].is_ascii_whitespace() {
                    p += 1;
                }
                if p >= self.b.len() {
                    return Err(GeomError::Truncated {
                        path: self.path.to_path_buf(),
                        msg: format!("{what}: expected {n} values, found {k}"),
                    });
                }
                while p < self.b.len() && !self.b[p].is_ascii_whitespace() {
                    p += 1;
                }
                k += 1;
            }
            self.pos = p;
            binary::parse_ascii_values(&self.b[start..p], t, self.path, self.b, start, what)
        }
    }
}

fn legacy_type(s: &str) -> Option<ScalarType> {
    Some(match s.to_ascii_lowercase().as_str() {
        "unsigned_char" | "vtktypeuint8" | "bit" => ScalarType::UInt8,
        "char" | "signed_char" | "vtktypeint8" => ScalarType::Int8,
        "unsigned_short" | "vtktypeuint16" => ScalarType::UInt16,
        "short" | "vtktypeint16" => ScalarType::Int16,
        "unsigned_int" | "vtktypeuint32" => ScalarType::UInt32,
        "int" | "vtktypeint32" => ScalarType::Int32,
        // `long` is 64-bit on the LP64 platforms VTK files come from.
        "unsigned_long" | "vtktypeuint64" | "unsigned_long_long" => ScalarType::UInt64,
        "long" | "vtktypeint64" | "vtkidtype" | "long_long" => ScalarType::Int64,
        "float" | "vtktypefloat32" => ScalarType::Float32,
        "double" | "vtktypefloat64" => ScalarType::Float64,
        _ => return None,
    })
}

/// Type names understood by both VTK's legacy reader and meshio's 4.2 reader. `long` is 64-bit on the LP64
/// platforms msml runs on (VTK's own `vtktypeint64` is not understood by meshio in 4.2 files).
fn legacy_name(t: ScalarType) -> &'static str {
    match t {
        ScalarType::Int8 => "char",
        ScalarType::UInt8 => "unsigned_char",
        ScalarType::Int16 => "short",
        ScalarType::UInt16 => "unsigned_short",
        ScalarType::Int32 => "int",
        ScalarType::UInt32 => "unsigned_int",
        ScalarType::Int64 => "long",
        ScalarType::UInt64 => "unsigned_long",
        ScalarType::Float32 => "float",
        ScalarType::Float64 => "double",
    }
}

/// VTK escapes blanks and other special characters in legacy array names as `%XX`.
fn decode_name(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn encode_name(s: &str) -> String {
    let mut o = String::new();
    for c in s.bytes() {
        if c <= b' ' || c == b'%' || c >= 0x7f || c == b'"' {
            o.push_str(&format!("%{c:02X}"));
        } else {
            o.push(c as char);
        }
    }
    if o.is_empty() {
        o.push_str("unnamed");
    }
    o
}

fn parse_type(lx: &Lex<'_>, w: &str) -> Result<ScalarType, GeomError> {
    legacy_type(w).ok_or_else(|| GeomError::Unsupported {
        path: lx.path.to_path_buf(),
        msg: format!("data type '{w}' (line {})", line_of(lx.b, lx.pos)),
    })
}

/// Cells of a `CELLS`/`POLYGONS`/… section: classic count-prefixed or 5.1 OFFSETS/CONNECTIVITY.
fn read_cell_section(lx: &mut Lex<'_>, keyword: &str, npoints: usize) -> Result<(Vec<usize>, Vec<u32>), GeomError> {
    let a = lx.count(&format!("{keyword} count"))?;
    let b = lx.count(&format!("{keyword} size"))?;
    let mut offsets = Vec::new();
    let mut conn = Vec::new();
    let kw_pos = lx.pos;
    if lx.peek_word() == Some(b"OFFSETS") {
        // 5.1: a = number of offsets (cells + 1), b = connectivity size.
        lx.word();
        let t = lx.need_word("OFFSETS type")?;
        let t = parse_type(lx, &t)?;
        let offs = lx.values(a, t, &format!("{keyword} OFFSETS"))?.to_i64_vec();
        let kw = lx.need_word("CONNECTIVITY")?;
        if kw != "CONNECTIVITY" {
            return Err(lx.err(format!("expected CONNECTIVITY after OFFSETS, found '{kw}'")));
        }
        let t = lx.need_word("CONNECTIVITY type")?;
        let t = parse_type(lx, &t)?;
        let c = lx.values(b, t, &format!("{keyword} CONNECTIVITY"))?.to_i64_vec();
        let mut prev = 0i64;
        for (i, &o) in offs.iter().enumerate() {
            if o < prev || o as u64 > c.len() as u64 || (i == 0 && o != 0) {
                return Err(lx.err_at(kw_pos, format!("{keyword} OFFSETS entry {i} is {o}")));
            }
            prev = o;
            offsets.push(o as usize);
        }
        if offsets.is_empty() {
            offsets.push(0);
        }
        if prev as usize != c.len() {
            return Err(GeomError::ArraySize {
                path: lx.path.to_path_buf(),
                array: format!("{keyword} CONNECTIVITY"),
                expected: prev as usize,
                found: c.len(),
            });
        }
        for (j, &p) in c.iter().enumerate() {
            if p < 0 || p as u64 >= npoints as u64 {
                let cell = offsets.partition_point(|&o| o <= j).saturating_sub(1);
                return Err(GeomError::IndexOutOfRange {
                    path: lx.path.to_path_buf(),
                    line: None,
                    entity: format!("{keyword} cell {cell}"),
                    index: p,
                    count: npoints,
                });
            }
            conn.push(p as u32);
        }
    } else {
        let v = lx.values(b, ScalarType::Int32, keyword)?.to_i64_vec();
        offsets.push(0);
        let mut i = 0;
        for cell in 0..a {
            if i >= v.len() {
                return Err(GeomError::ArraySize {
                    path: lx.path.to_path_buf(),
                    array: keyword.to_string(),
                    expected: b + 1,
                    found: b,
                });
            }
            let n = v[i];
            if n < 0 || (i as i64 + 1 + n) as usize > v.len() {
                return Err(
                    lx.err_at(kw_pos, format!("{keyword}: cell {cell} claims {n} points, past the {b} listed values"))
                );
            }
            for &p in &v[i + 1..i + 1 + n as usize] {
                if p < 0 || p as u64 >= npoints as u64 {
                    return Err(GeomError::IndexOutOfRange {
                        path: lx.path.to_path_buf(),
                        line: if lx.binary { None } else { Some(line_of(lx.b, kw_pos)) },
                        entity: format!("{keyword} cell {cell}"),
                        index: p,
                        count: npoints,
                    });
                }
                conn.push(p as u32);
            }
            i += 1 + n as usize;
            offsets.push(conn.len());
        }
        if i != v.len() {
            return Err(GeomError::ArraySize {
                path: lx.path.to_path_buf(),
                array: keyword.to_string(),
                expected: i,
                found: v.len(),
            });
        }
    }
    Ok((offsets, conn))
}

/// Attribute data after `POINT_DATA n` / `CELL_DATA n`, up to the next section keyword.
fn read_attribute_block(lx: &mut Lex<'_>, n: usize, into: &mut Attributes) -> Result<(), GeomError> {
    loop {
        let Some(w) = lx.peek_word() else {
            return Ok(());
        };
        let w = String::from_utf8_lossy(w).into_owned();
        match w.as_str() {
            "SCALARS" => {
                lx.word();
                let name = decode_name(&lx.need_word("SCALARS name")?);
                let t = lx.need_word("SCALARS type")?;
                let t = parse_type(lx, &t)?;
                // Optional component count on the rest of the keyword line.
                let save = lx.pos;
                let rest = String::from_utf8_lossy(lx.rest_of_line()).into_owned();
                let comps = match rest.split_ascii_whitespace().next() {
                    Some(c) => c
                        .parse::<usize>()
                        .map_err(|_| lx.err_at(save, format!("SCALARS {name}: bad component count '{c}'")))?,
                    None => 1,
                };
                if comps == 0 || comps > 4 {
                    return Err(lx.err_at(save, format!("SCALARS {name}: {comps} components (1–4 allowed)")));
                }
                if lx.peek_word() == Some(b"LOOKUP_TABLE") {
                    lx.word();
                    lx.need_word("LOOKUP_TABLE name")?;
                } else if lx.pos > 0 && lx.b[lx.pos - 1] == b'\n' {
                    // No LOOKUP_TABLE line: step back onto the newline so binary data starts right after it.
                    lx.pos -= 1;
                }
                let v = lx.values(n.saturating_mul(comps), t, &format!("SCALARS {name}"))?;
                into.set(DataArray::new(name, comps, v));
            }
            "VECTORS" | "NORMALS" | "TENSORS" => {
                lx.word();
                let comps = if w == "TENSORS" { 9 } else { 3 };
                let name = decode_name(&lx.need_word(&format!("{w} name"))?);
                let t = lx.need_word(&format!("{w} type"))?;
                let t = parse_type(lx, &t)?;
                let v = lx.values(n.saturating_mul(comps), t, &format!("{w} {name}"))?;
                into.set(DataArray::new(name, comps, v));
            }
            "COLOR_SCALARS" => {
                lx.word();
                let name = decode_name(&lx.need_word("COLOR_SCALARS name")?);
                let comps = lx.count("COLOR_SCALARS components")?;
                let t = if lx.binary { ScalarType::UInt8 } else { ScalarType::Float32 };
                let v = lx.values(n.saturating_mul(comps), t, &format!("COLOR_SCALARS {name}"))?;
                into.set(DataArray::new(name, comps.max(1), v));
            }
            "TEXTURE_COORDINATES" => {
                lx.word();
                let name = decode_name(&lx.need_word("TEXTURE_COORDINATES name")?);
                let comps = lx.count("TEXTURE_COORDINATES dimension")?;
                let t = lx.need_word("TEXTURE_COORDINATES type")?;
                let t = parse_type(lx, &t)?;
                let v = lx.values(n.saturating_mul(comps), t, &format!("TEXTURE_COORDINATES {name}"))?;
                into.set(DataArray::new(name, comps.max(1), v));
            }
            "LOOKUP_TABLE" => {
                // A colour table definition: n RGBA tuples we do not keep.
                lx.word();
                lx.need_word("LOOKUP_TABLE name")?;
                let k = lx.count("LOOKUP_TABLE size")?;
                let t = if lx.binary { ScalarType::UInt8 } else { ScalarType::Float32 };
                lx.values(k.saturating_mul(4), t, "LOOKUP_TABLE")?;
            }
            "FIELD" => {
                lx.word();
                for a in read_field(lx)? {
                    if a.tuples() != n {
                        return Err(lx.err(format!(
                            "FIELD array '{}' has {} tuples, expected {n}",
                            a.name,
                            a.tuples()
                        )));
                    }
                    into.set(a);
                }
            }
            "METADATA" => skip_metadata(lx),
            _ => return Ok(()),
        }
    }
}

fn read_field(lx: &mut Lex<'_>) -> Result<Vec<DataArray>, GeomError> {
    lx.need_word("FIELD name")?;
    let k = lx.count("FIELD array count")?;
    let mut out = Vec::new();
    for _ in 0..k {
        if lx.peek_word() == Some(b"METADATA") {
            skip_metadata(lx);
        }
        let name = decode_name(&lx.need_word("FIELD array name")?);
        let comps = lx.count(&format!("FIELD {name} components"))?;
        let tuples = lx.count(&format!("FIELD {name} tuples"))?;
        let t = lx.need_word(&format!("FIELD {name} type"))?;
        let t = parse_type(lx, &t)?;
        let v = lx.values(comps.saturating_mul(tuples), t, &format!("FIELD {name}"))?;
        out.push(DataArray::new(name, comps.max(1), v));
    }
    Ok(out)
}

/// `METADATA` blocks (VTK ≥ 8 writes component names and information keys) end at an empty line.
fn skip_metadata(lx: &mut Lex<'_>) {
    lx.word();
    lx.rest_of_line();
    loop {
        if lx.pos >= lx.b.len() {
            return;
        }
        let l = lx.rest_of_line();
        if l.iter().all(|c| c.is_ascii_whitespace()) {
            return;
        }
    }
}

/// Read a legacy `.vtk` file from memory.
pub(crate) fn read_bytes(path: &Path, b: &[u8]) -> Result<Dataset, GeomError> {
    let mut lx = Lex { b, pos: 0, path, binary: false };
    let first = String::from_utf8_lossy(lx.rest_of_line()).into_owned();
    if !first.trim_start().starts_with("# vtk DataFile") {
        return Err(GeomError::Parse {
            path: path.to_path_buf(),
            line: Some(1),
            msg: "not a legacy VTK file (first line must be '# vtk DataFile Version x.x')".into(),
        });
    }
    lx.rest_of_line(); // title
    let mode = lx.need_word("ASCII or BINARY")?;
    lx.binary = match mode.to_ascii_uppercase().as_str() {
        "ASCII" => false,
        "BINARY" => true,
        o => return Err(lx.err(format!("expected ASCII or BINARY, found '{o}'"))),
    };
    let kw = lx.need_word("DATASET")?;
    if kw != "DATASET" {
        return Err(lx.err(format!("expected DATASET, found '{kw}'")));
    }
    let kind = lx.need_word("dataset type")?.to_ascii_uppercase();
    let mut points: Vec<P3> = Vec::new();
    let mut coord_type = CoordType::Float64;
    let mut sections: Vec<(String, Vec<usize>, Vec<u32>)> = Vec::new();
    let mut cell_types: Option<Vec<i64>> = None;
    let mut point_data = Attributes::default();
    let mut cell_data = Attributes::default();
    let (mut dims, mut origin, mut spacing) = ([0usize; 3], [0.0; 3], [1.0; 3]);
    let mut have_dims = false;
    while let Some(w) = lx.word() {
        let w = String::from_utf8_lossy(w).into_owned();
        match w.as_str() {
            "POINTS" => {
                let n = lx.count("POINTS count")?;
                let t = lx.need_word("POINTS type")?;
                let t = parse_type(&lx, &t)?;
                coord_type = if t == ScalarType::Float32 { CoordType::Float32 } else { CoordType::Float64 };
                let v = lx.values(n.saturating_mul(3), t, "POINTS")?.to_f64_vec();
                points = v.chunks_exact(3).map(|c| P3::new(c[0], c[1], c[2])).collect();
            }
            "CELLS" | "VERTICES" | "LINES" | "POLYGONS" | "TRIANGLE_STRIPS" => {
                let (o, c) = read_cell_section(&mut lx, &w, points.len())?;
                sections.push((w, o, c));
            }
            "CELL_TYPES" => {
                let n = lx.count("CELL_TYPES count")?;
                cell_types = Some(lx.values(n, ScalarType::Int32, "CELL_TYPES")?.to_i64_vec());
            }
            "POINT_DATA" => {
                let n = lx.count("POINT_DATA count")?;
                let expected = if kind == "STRUCTURED_POINTS" { dims[0] * dims[1] * dims[2] } else { points.len() };
                if n != expected {
                    return Err(lx.err(format!("POINT_DATA {n}, but the data set has {expected} points")));
                }
                read_attribute_block(&mut lx, n, &mut point_data)?;
            }
            "CELL_DATA" => {
                let n = lx.count("CELL_DATA count")?;
                read_attribute_block(&mut lx, n, &mut cell_data)?;
                let expected: usize = sections.iter().map(|s| s.1.len() - 1).sum();
                if kind != "STRUCTURED_POINTS" && n != expected {
                    return Err(lx.err(format!("CELL_DATA {n}, but the data set has {expected} cells")));
                }
            }
            "FIELD" => {
                // Data-set level field data (e.g. TIME): read and drop.
                read_field(&mut lx)?;
            }
            "METADATA" => {
                lx.pos -= "METADATA".len();
                skip_metadata(&mut lx);
            }
            "DIMENSIONS" => {
                for d in &mut dims {
                    *d = lx.count("DIMENSIONS")?;
                }
                if dims[0].checked_mul(dims[1]).and_then(|v| v.checked_mul(dims[2])).is_none_or(|v| v > 1 << 40) {
                    return Err(lx.err(format!("DIMENSIONS {dims:?} are too large")));
                }
                have_dims = true;
            }
            "ORIGIN" => {
                for o in &mut origin {
                    *o = lx.float("ORIGIN")?;
                }
            }
            "SPACING" | "ASPECT_RATIO" => {
                for s in &mut spacing {
                    *s = lx.float("SPACING")?;
                }
            }
            o => return Err(lx.err(format!("unexpected keyword '{}'", o.chars().take(40).collect::<String>()))),
        }
    }
    match kind.as_str() {
        "UNSTRUCTURED_GRID" => {
            let (offsets, connectivity) = match sections.iter().find(|s| s.0 == "CELLS") {
                Some(s) => (s.1.clone(), s.2.clone()),
                None => (vec![0], Vec::new()),
            };
            let nc = offsets.len() - 1;
            let types = cell_types.unwrap_or_default();
            if types.len() != nc {
                return Err(GeomError::CountMismatch {
                    path: path.to_path_buf(),
                    line: None,
                    what: "cell types".into(),
                    declared: nc,
                    found: types.len(),
                });
            }
            let mut kinds = Vec::with_capacity(nc);
            for (i, &t) in types.iter().enumerate() {
                let k = u8::try_from(t).ok().and_then(CellKind::from_vtk_type).ok_or_else(|| {
                    GeomError::Unsupported { path: path.to_path_buf(), msg: format!("cell {i} has VTK cell type {t}") }
                })?;
                let len = offsets[i + 1] - offsets[i];
                if !k.accepts_node_count(len) {
                    return Err(GeomError::Parse {
                        path: path.to_path_buf(),
                        line: None,
                        msg: format!("cell {i} is a {k:?} with {len} points"),
                    });
                }
                kinds.push(k);
            }
            check_len(path, &cell_data, nc, "CELL_DATA")?;
            Ok(Dataset::Unstructured(UnstructuredGrid {
                points,
                kinds,
                offsets,
                connectivity,
                point_data,
                cell_data,
                coord_type,
            }))
        }
        "POLYDATA" => {
            let mut s = TriSurface { points, coord_type, point_data, ..Default::default() };
            // VTK orders polydata cells verts, lines, polys, strips regardless of section order in the file.
            let mut src = Vec::new();
            let get = |k: &str| sections.iter().find(|s| s.0 == k);
            let mut cell = 0usize;
            let mut expanded = false;
            if let Some((_, o, c)) = get("VERTICES") {
                for w in o.windows(2) {
                    s.verts.push(c[w[0]..w[1]].to_vec());
                    src.push(cell);
                    cell += 1;
                }
            }
            if let Some((_, o, c)) = get("LINES") {
                for w in o.windows(2) {
                    s.lines.push(c[w[0]..w[1]].to_vec());
                    src.push(cell);
                    cell += 1;
                }
            }
            if let Some((_, o, c)) = get("POLYGONS") {
                for (i, w) in o.windows(2).enumerate() {
                    let p = &c[w[0]..w[1]];
                    if p.len() < 3 {
                        return Err(GeomError::Parse {
                            path: path.to_path_buf(),
                            line: None,
                            msg: format!("POLYGONS cell {i} has {} points", p.len()),
                        });
                    }
                    for k in 1..p.len() - 1 {
                        s.triangles.push([p[0], p[k], p[k + 1]]);
                        src.push(cell);
                    }
                    expanded |= p.len() > 3;
                    cell += 1;
                }
            }
            if let Some((_, o, c)) = get("TRIANGLE_STRIPS") {
                for (i, w) in o.windows(2).enumerate() {
                    let p = &c[w[0]..w[1]];
                    if p.len() < 3 {
                        return Err(GeomError::Parse {
                            path: path.to_path_buf(),
                            line: None,
                            msg: format!("TRIANGLE_STRIPS cell {i} has {} points", p.len()),
                        });
                    }
                    for k in 0..p.len() - 2 {
                        s.triangles.push(if k % 2 == 0 {
                            [p[k], p[k + 1], p[k + 2]]
                        } else {
                            [p[k + 1], p[k], p[k + 2]]
                        });
                        src.push(cell);
                    }
                    expanded = true;
                    cell += 1;
                }
            }
            check_len(path, &cell_data, cell, "CELL_DATA")?;
            s.cell_data = if expanded { cell_data.select_tuples(&src) } else { cell_data };
            Ok(Dataset::PolyData(s))
        }
        "STRUCTURED_POINTS" => {
            if !have_dims {
                return Err(GeomError::Parse { path: path.to_path_buf(), line: None, msg: "no DIMENSIONS".into() });
            }
            Ok(Dataset::Image(ImageData { origin, spacing, dims, point_data }))
        }
        o => Err(GeomError::Unsupported { path: path.to_path_buf(), msg: format!("legacy DATASET {o}") }),
    }
}

fn check_len(path: &Path, a: &Attributes, n: usize, what: &str) -> Result<(), GeomError> {
    for arr in &a.arrays {
        if arr.tuples() != n {
            return Err(GeomError::ArraySize {
                path: path.to_path_buf(),
                array: format!("{what} {}", arr.name),
                expected: n * arr.components,
                found: arr.values.len(),
            });
        }
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------------------------
// Writing
// ------------------------------------------------------------------------------------------------------------

struct Out {
    b: Vec<u8>,
    binary: bool,
}

impl Out {
    fn text(&mut self, s: &str) {
        self.b.extend_from_slice(s.as_bytes());
    }
    fn values(&mut self, v: &ArrayValues, per_line: usize) {
        if self.binary {
            self.b.extend_from_slice(&binary::values_to_bytes(v, true));
            self.b.push(b'\n');
        } else {
            let n = v.len();
            let per = per_line.max(1);
            for i in 0..n {
                self.text(&binary::fmt_value(v, i));
                self.b.push(if (i + 1) % per == 0 || i + 1 == n { b'\n' } else { b' ' });
            }
        }
    }
    /// Classic layout: `KW ncells size` then per cell `n id_1 … id_n` (Int32).
    fn cells(&mut self, kw: &str, offsets: &[usize], conn: &[u32]) {
        let offs: Vec<usize> = if offsets.is_empty() { vec![0] } else { offsets.to_vec() };
        let ncells = offs.len() - 1;
        let mut v = Vec::with_capacity(ncells + conn.len());
        for w in offs.windows(2) {
            v.push((w[1] - w[0]) as i32);
            v.extend(conn[w[0]..w[1]].iter().map(|&c| c as i32));
        }
        self.text(&format!("{kw} {ncells} {}\n", v.len()));
        if self.binary {
            self.values(&ArrayValues::Int32(v), 1);
        } else {
            let mut line = String::new();
            for w in offs.windows(2) {
                line.clear();
                line.push_str(&(w[1] - w[0]).to_string());
                for &c in &conn[w[0]..w[1]] {
                    line.push(' ');
                    line.push_str(&c.to_string());
                }
                line.push('\n');
                self.text(&line);
            }
        }
    }
    fn attributes(&mut self, kw: &str, n: usize, a: &Attributes) {
        if a.arrays.is_empty() {
            return;
        }
        self.text(&format!("{kw} {n}\n"));
        // The first array (1–4 components) is the active SCALARS; all others go into one FIELD block, in order.
        // VTK's reader keeps only the first SCALARS/VECTORS unless told otherwise, but always reads FIELD arrays.
        let mut rest = &a.arrays[..];
        if let Some(first) = a.arrays.first().filter(|x| x.components <= 4) {
            self.text(&format!(
                "SCALARS {} {} {}\nLOOKUP_TABLE default\n",
                encode_name(&first.name),
                legacy_name(first.values.scalar_type()),
                first.components
            ));
            self.values(&first.values, first.components.max(6));
            rest = &a.arrays[1..];
        }
        if !rest.is_empty() {
            self.text(&format!("FIELD FieldData {}\n", rest.len()));
            for arr in rest {
                self.text(&format!(
                    "{} {} {} {}\n",
                    encode_name(&arr.name),
                    arr.components,
                    arr.tuples(),
                    legacy_name(arr.values.scalar_type())
                ));
                self.values(&arr.values, arr.components.max(6));
            }
        }
    }
}

fn points_values(p: &[P3], ct: CoordType) -> ArrayValues {
    match ct {
        CoordType::Float32 => {
            ArrayValues::Float32(p.iter().flat_map(|q| [q.x as f32, q.y as f32, q.z as f32]).collect())
        }
        CoordType::Float64 => ArrayValues::Float64(p.iter().flat_map(|q| [q.x, q.y, q.z]).collect()),
    }
}

fn header(d: &str, opts: &WriteOptions) -> Out {
    let binary = opts.encoding != Encoding::Ascii;
    let mut o = Out { b: Vec::new(), binary };
    o.text("# vtk DataFile Version 4.2\nmsml\n");
    o.text(if binary { "BINARY\n" } else { "ASCII\n" });
    o.text(&format!("DATASET {d}\n"));
    o
}

/// Serialise any data set as legacy VTK (ascii when `opts.encoding` is [`Encoding::Ascii`], else binary).
pub(crate) fn bytes(d: &Dataset, opts: &WriteOptions) -> Vec<u8> {
    match d {
        Dataset::Unstructured(g) => {
            let mut o = header("UNSTRUCTURED_GRID", opts);
            let pv = points_values(&g.points, g.coord_type);
            o.text(&format!("POINTS {} {}\n", g.points.len(), legacy_name(pv.scalar_type())));
            o.values(&pv, 9);
            o.cells("CELLS", &g.offsets, &g.connectivity);
            o.text(&format!("CELL_TYPES {}\n", g.kinds.len()));
            o.values(&ArrayValues::Int32(g.kinds.iter().map(|k| k.vtk_type() as i32).collect()), 9);
            o.attributes("POINT_DATA", g.points.len(), &g.point_data);
            o.attributes("CELL_DATA", g.num_cells(), &g.cell_data);
            o.b
        }
        Dataset::PolyData(s) => {
            let mut o = header("POLYDATA", opts);
            let pv = points_values(&s.points, s.coord_type);
            o.text(&format!("POINTS {} {}\n", s.points.len(), legacy_name(pv.scalar_type())));
            o.values(&pv, 9);
            let flat = |c: &[Vec<u32>]| {
                let mut off = vec![0];
                let mut conn = Vec::new();
                for x in c {
                    conn.extend_from_slice(x);
                    off.push(conn.len());
                }
                (off, conn)
            };
            if !s.verts.is_empty() {
                let (a, b) = flat(&s.verts);
                o.cells("VERTICES", &a, &b);
            }
            if !s.lines.is_empty() {
                let (a, b) = flat(&s.lines);
                o.cells("LINES", &a, &b);
            }
            if !s.triangles.is_empty() {
                let off: Vec<usize> = (0..=s.triangles.len()).map(|i| 3 * i).collect();
                let conn: Vec<u32> = s.triangles.iter().flatten().copied().collect();
                o.cells("POLYGONS", &off, &conn);
            }
            o.attributes("POINT_DATA", s.points.len(), &s.point_data);
            o.attributes("CELL_DATA", s.num_cells(), &s.cell_data);
            o.b
        }
        Dataset::Image(im) => {
            let mut o = header("STRUCTURED_POINTS", opts);
            o.text(&format!("DIMENSIONS {} {} {}\n", im.dims[0], im.dims[1], im.dims[2]));
            let f3 = |a: [f64; 3]| a.iter().map(|&v| fmt_f64(v)).collect::<Vec<_>>().join(" ");
            o.text(&format!("SPACING {}\nORIGIN {}\n", f3(im.spacing), f3(im.origin)));
            o.attributes("POINT_DATA", im.num_voxels(), &im.point_data);
            o.b
        }
    }
}
