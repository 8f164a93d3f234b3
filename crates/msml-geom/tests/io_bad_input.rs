//! Bad input: every reader reports the file and what is wrong, with a stable code, and never panics —
//! checked on the named defects and on a few thousand deterministic random mutations of small valid files.

mod common;

use std::path::Path;

use common::*;
use msml_geom::io::{self, Encoding, Format, GeomError, WriteOptions};
use msml_geom::*;

fn err(bytes: &[u8], f: Format) -> GeomError {
    match io::read_from_bytes_named(bytes, f, Path::new("bad/segmentation.vtp")) {
        Ok(d) => panic!("accepted bad input as {}", d.kind_name()),
        Err(e) => {
            assert!(e.to_string().starts_with("bad/segmentation.vtp"), "error must name the file: {e}");
            e
        }
    }
}

fn small_grid() -> UnstructuredGrid {
    let mut g = UnstructuredGrid { offsets: vec![0], ..Default::default() };
    g.points = (0..6).map(|i| P3::new(i as f64, (i * i) as f64, 0.5)).collect();
    g.push_cell(CellKind::Tetra, &[0, 1, 2, 3]);
    g.push_cell(CellKind::Triangle, &[3, 4, 5]);
    g.point_data.arrays.push(DataArray::int32("VertexIDs", vec![0, 1, 2, 3, 4, 5]));
    g.cell_data.arrays.push(DataArray::int32("MaterialIds", vec![10, 17]));
    g
}

fn xml(g: &UnstructuredGrid, o: &WriteOptions) -> Vec<u8> {
    io::to_bytes(&Dataset::Unstructured(g.clone()), Format::Vtu, o).unwrap()
}

#[test]
fn truncated_files() {
    let g = small_grid();
    for o in [WriteOptions::default(), WriteOptions::ascii(), WriteOptions::with_encoding(Encoding::AppendedRaw)] {
        let b = xml(&g, &o);
        let e = err(&b[..b.len() / 2], Format::Vtu);
        assert!(matches!(e.code(), "geom.io.truncated" | "geom.io.parse"), "{e}");
    }
    let b = io::to_bytes(&Dataset::Unstructured(g.clone()), Format::LegacyVtk, &WriteOptions::default()).unwrap();
    let e = err(&b[..b.len() - 30], Format::LegacyVtk);
    assert_eq!(e.code(), "geom.io.truncated", "{e}");
    let s = g.to_surface().unwrap_err();
    assert_eq!(s.kind, CellKind::Tetra);
    let surf = TriSurface { points: g.points.clone(), triangles: vec![[0, 1, 2], [3, 4, 5]], ..Default::default() };
    let b = io::to_bytes(&Dataset::PolyData(surf), Format::Stl, &WriteOptions::default()).unwrap();
    let e = err(&b[..b.len() - 7], Format::Stl);
    assert!(e.to_string().contains("binary STL"), "{e}");
}

#[test]
fn wrong_number_of_points() {
    let g = small_grid();
    for o in [WriteOptions::default(), WriteOptions::ascii()] {
        let b = String::from_utf8(xml(&g, &o)).unwrap().replace("NumberOfPoints=\"6\"", "NumberOfPoints=\"7\"");
        let e = err(b.as_bytes(), Format::Vtu);
        assert!(e.to_string().contains("expects 21 values, found 18"), "{e}");
        assert_eq!(e.code(), "geom.io.array_size");
    }
}

#[test]
fn invalid_base64() {
    let b = String::from_utf8(xml(&small_grid(), &WriteOptions::default())).unwrap();
    // Corrupt the payload of the points array with a character outside the base64 alphabet.
    let at = b.find("Name=\"Points\"").unwrap();
    let start = at + b[at..].find('>').unwrap() + 1;
    let start = start + b[start..].find(|c: char| !c.is_whitespace()).unwrap() + 40;
    let mut bytes = b.into_bytes();
    bytes[start] = b'*';
    let e = err(&bytes, Format::Vtu);
    assert_eq!(e.code(), "geom.io.base64", "{e}");
    assert!(e.to_string().contains("DataArray 'Points'"), "{e}");
}

#[test]
fn bad_zlib_stream() {
    // Appended raw, UInt64 header: the first array's zlib stream starts after the 4-word header.
    let b = xml(&small_grid(), &WriteOptions::with_encoding(Encoding::AppendedRaw));
    let data = b.windows(5).position(|w| w == b"    _").unwrap() + 5;
    let mut bytes = b.clone();
    for k in 0..6 {
        bytes[data + 32 + 2 + k] ^= 0x5a;
    }
    let e = err(&bytes, Format::Vtu);
    assert_eq!(e.code(), "geom.io.zlib", "{e}");
    assert!(e.to_string().contains("bad zlib stream"), "{e}");
}

#[test]
fn index_out_of_range() {
    let ascii = String::from_utf8(xml(&small_grid(), &WriteOptions::ascii())).unwrap();
    let bad = ascii.replacen("\n          0 1 2 3 3 4\n", "\n          0 1 2 3 3 99\n", 1);
    assert_ne!(bad, ascii, "connectivity line not found:\n{ascii}");
    let e = err(bad.as_bytes(), Format::Vtu);
    assert_eq!(e.code(), "geom.io.index_out_of_range");
    assert!(e.to_string().contains("Cells cell 1 refers to point 99, but there are only 6 points"), "{e}");

    let vtk = String::from_utf8(
        io::to_bytes(&Dataset::Unstructured(small_grid()), Format::LegacyVtk, &WriteOptions::ascii()).unwrap(),
    )
    .unwrap();
    let bad = vtk.replacen("3 3 4 5\n", "3 3 4 6\n", 1);
    assert_ne!(bad, vtk);
    let e = err(bad.as_bytes(), Format::LegacyVtk);
    assert_eq!(e.code(), "geom.io.index_out_of_range", "{e}");

    let inp = "3 1 0 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n0 10 tri 0 1 7\n";
    let e = err(inp.as_bytes(), Format::Inp);
    assert!(matches!(e, GeomError::IndexOutOfRange { line: Some(5), index: 7, .. }), "{e:?}");
}

#[test]
fn non_numeric_ascii() {
    let ascii = String::from_utf8(xml(&small_grid(), &WriteOptions::ascii())).unwrap();
    let bad = ascii.replacen(" 10 17", " 10 seventeen", 1);
    assert_ne!(bad, ascii);
    let e = err(bad.as_bytes(), Format::Vtu);
    let line = bad.lines().position(|l| l.contains("seventeen")).unwrap() + 1;
    assert!(matches!(e, GeomError::Parse { line: Some(l), .. } if l == line), "{e:?}");
    assert!(e.to_string().contains("'seventeen' is not a valid Int32 value"), "{e}");

    let vtk = String::from_utf8(
        io::to_bytes(&Dataset::Unstructured(small_grid()), Format::LegacyVtk, &WriteOptions::ascii()).unwrap(),
    )
    .unwrap();
    let bad = vtk.replacen("POINTS 6 double\n0", "POINTS 6 double\nx0", 1);
    let e = err(bad.as_bytes(), Format::LegacyVtk);
    assert!(matches!(e, GeomError::Parse { line: Some(6), .. }), "{e:?}");

    let e = err(b"2 0 0 0 0\n0 1.0 2.0 3.0\n1 1.0 zwei 3.0\n", Format::Inp);
    assert!(matches!(e, GeomError::Parse { line: Some(3), .. }), "{e:?}");
    assert!(e.to_string().contains("'zwei' is not a number"), "{e}");

    let e = err(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 oops\n", Format::Stl);
    assert!(matches!(e, GeomError::Parse { line: Some(5), .. }), "{e:?}");
}

#[test]
fn unknown_extension_and_missing_file() {
    let e = io::read(Path::new("/nonexistent/dir/mesh.vtu")).unwrap_err();
    assert_eq!(e.code(), "geom.io.os");
    assert!(e.to_string().contains("/nonexistent/dir/mesh.vtu"));
    assert_eq!(io::read(Path::new("mesh.off")).unwrap_err().code(), "geom.io.unknown_format");
}

/// Small valid files of every reader, in several encodings.
fn corpus() -> Vec<(Format, Vec<u8>)> {
    let mut r = Rng::new(99);
    let mut out = Vec::new();
    let encs = [
        WriteOptions::default(),
        WriteOptions::ascii(),
        WriteOptions::with_encoding(Encoding::AppendedRaw),
        WriteOptions::with_encoding(Encoding::AppendedBase64),
        WriteOptions { compression: io::Compression::None, header_type: io::HeaderType::UInt32, ..Default::default() },
    ];
    for o in &encs {
        let s = random_surface(&mut r);
        let g = random_grid(&mut r);
        let im = random_image(&mut r);
        out.push((Format::Vtp, io::to_bytes(&Dataset::PolyData(s.clone()), Format::Vtp, o).unwrap()));
        out.push((Format::Vtu, io::to_bytes(&Dataset::Unstructured(g.clone()), Format::Vtu, o).unwrap()));
        out.push((Format::Vti, io::to_bytes(&Dataset::Image(im.clone()), Format::Vti, o).unwrap()));
    }
    for o in &encs[..2] {
        out.push((
            Format::LegacyVtk,
            io::to_bytes(&Dataset::PolyData(random_surface(&mut r)), Format::LegacyVtk, o).unwrap(),
        ));
        out.push((
            Format::LegacyVtk,
            io::to_bytes(&Dataset::Unstructured(random_grid(&mut r)), Format::LegacyVtk, o).unwrap(),
        ));
        out.push((
            Format::LegacyVtk,
            io::to_bytes(&Dataset::Image(random_image(&mut r)), Format::LegacyVtk, o).unwrap(),
        ));
        let mut s = random_surface(&mut r);
        s.lines.clear();
        s.verts.clear();
        s.cell_data = Attributes::default();
        out.push((Format::Stl, io::to_bytes(&Dataset::PolyData(s), Format::Stl, o).unwrap()));
    }
    let mut g = small_grid();
    g.point_data = Attributes::default();
    out.push((
        Format::Inp,
        io::to_bytes(&Dataset::Unstructured(g.clone()), Format::Inp, &WriteOptions::default()).unwrap(),
    ));
    g.point_data.arrays.push(DataArray::float64("T", vec![1.0; 6]));
    let o = WriteOptions { ucd_data_sections: true, ..Default::default() };
    out.push((Format::Inp, io::to_bytes(&Dataset::Unstructured(g), Format::Inp, &o).unwrap()));
    out
}

/// One random edit: flip bits, overwrite with a digit/space/tag character, delete or duplicate a range,
/// or truncate. Text-like edits dominate so that the parsers get past the first line.
fn mutate(r: &mut Rng, b: &[u8]) -> Vec<u8> {
    let mut v = b.to_vec();
    for _ in 0..1 + r.below(3) {
        if v.is_empty() {
            break;
        }
        let i = r.below(v.len());
        match r.below(7) {
            0 => v[i] ^= 1 << r.below(8),
            1 => v[i] = b"0123456789 -.e\n<>\"=_A+/"[r.below(23)],
            2 => {
                let n = 1 + r.below(16.min(v.len() - i));
                v.drain(i..i + n);
            }
            3 => {
                let n = 1 + r.below(32.min(v.len() - i));
                let chunk: Vec<u8> = v[i..i + n].to_vec();
                let j = r.below(v.len());
                v.splice(j..j, chunk);
            }
            4 => v.truncate(i),
            5 => v[i] = r.next_u64() as u8,
            _ => {
                // Replace a number with a huge or negative one.
                let s = [&b"999999999999"[..], b"-1", b"4294967296", b"18446744073709551615", b"0"][r.below(5)];
                v.splice(i..(i + 1).min(v.len()), s.iter().copied());
            }
        }
    }
    v
}

#[test]
fn random_mutations_never_panic() {
    let corpus = corpus();
    let mut r = Rng::new(2024);
    let mut outcomes = std::collections::BTreeMap::new();
    // MSML_IO_MUTATIONS=N runs N mutations instead of the CI default of 6000.
    let total: usize = std::env::var("MSML_IO_MUTATIONS").ok().and_then(|v| v.parse().ok()).unwrap_or(6000);
    let per_file = total / corpus.len() + 1;
    for (f, b) in &corpus {
        // The unmutated file reads.
        io::read_from_bytes(b, *f).unwrap_or_else(|e| panic!("{f:?} corpus file does not read: {e}"));
        for _ in 0..per_file {
            let m = mutate(&mut r, b);
            let res = std::panic::catch_unwind(|| io::read_from_bytes(&m, *f));
            match res {
                Err(_) => panic!("{f:?} reader panicked on a mutation:\n{}", String::from_utf8_lossy(&m)),
                Ok(Ok(_)) => *outcomes.entry("ok").or_insert(0) += 1,
                Ok(Err(e)) => {
                    assert!(e.to_string().starts_with("<memory>."), "{e}");
                    *outcomes.entry(e.code()).or_insert(0) += 1;
                }
            }
        }
    }
    // The mutations must actually exercise the error paths.
    let errors: usize = outcomes.iter().filter(|(k, _)| **k != "ok").map(|(_, v)| v).sum();
    assert!(errors > 1000, "{outcomes:?}");
    assert!(outcomes.len() >= 6, "too few distinct error kinds: {outcomes:?}");
    println!("mutation outcomes: {outcomes:?}");
}

/// Inputs cargo-fuzz found (`fuzz/run.sh`): each must be an error, not a panic (with overflow checks, as in the
/// fuzz and debug builds, the UCD data-section header `18446744073709551615` overflowed `count + 1`).
#[test]
fn fuzzer_found_inputs_are_errors() {
    let cases: [(&[u8], Format); 3] = [
        (b"000 000000000000000000000 \t041\n00000000000000000018446744073709551615", Format::Inp),
        (b"0 0 1 0 0\n2 18446744073709551615 18446744073709551615\n", Format::Inp),
        // A 60-byte file announcing 3 × 300 million nodal values (7.2 GB): refused before allocating.
        (b"3 1 300000000 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n1 1 tri 1 2 3\n1 300000000\nu, mm\n", Format::Inp),
    ];
    for (bytes, format) in cases {
        let res = std::panic::catch_unwind(|| io::read_from_bytes(bytes, format));
        match res {
            // Each is caught by the data-section checks, not by some earlier accident of the input.
            Ok(Err(e)) => {
                assert!(e.to_string().starts_with("<memory>") && e.to_string().contains("data section"), "{e}")
            }
            Ok(Ok(_)) => panic!("{:?} read without error", String::from_utf8_lossy(bytes)),
            Err(_) => panic!("{:?} panicked", String::from_utf8_lossy(bytes)),
        }
    }
}
