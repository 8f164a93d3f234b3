//! Round trips of every format and encoding on deterministic random meshes, byte-for-byte determinism,
//! and the cases that broke vtkio (zlib arrays of exactly 32 KiB / 64 KiB, appended raw data, empty
//! Verts/Strips).

mod common;

use common::*;
use msml_geom::io::{self, inp, Compression, Encoding, Format, HeaderType, WriteOptions};
use msml_geom::*;

/// Every VTK XML encoding × compressor × header width, plus a tiny block size to force many zlib blocks.
fn xml_options() -> Vec<WriteOptions> {
    let mut v = Vec::new();
    for enc in [Encoding::Ascii, Encoding::Binary, Encoding::AppendedRaw, Encoding::AppendedBase64] {
        let comps: &[Compression] = if enc == Encoding::Ascii {
            &[Compression::None]
        } else {
            &[Compression::None, Compression::Zlib { level: 1 }]
        };
        for &compression in comps {
            for header_type in [HeaderType::UInt32, HeaderType::UInt64] {
                for block_size in [32768, 48] {
                    v.push(WriteOptions { encoding: enc, compression, header_type, block_size, ..Default::default() });
                }
            }
        }
    }
    v
}

fn legacy_options() -> Vec<WriteOptions> {
    vec![WriteOptions::ascii(), WriteOptions::default()]
}

#[test]
fn vtp_round_trip_random_surfaces() {
    let mut r = Rng::new(1);
    for _ in 0..40 {
        let s = random_surface(&mut r);
        let d = Dataset::PolyData(s);
        for o in xml_options() {
            let b = io::to_bytes(&d, Format::Vtp, &o).unwrap();
            let back = io::read_from_bytes(&b, Format::Vtp).unwrap_or_else(|e| panic!("{o:?}: {e}"));
            assert_eq!(back, d, "{o:?}");
        }
    }
}

#[test]
fn vtu_round_trip_random_grids() {
    let mut r = Rng::new(2);
    for _ in 0..40 {
        let d = Dataset::Unstructured(random_grid(&mut r));
        for o in xml_options() {
            let b = io::to_bytes(&d, Format::Vtu, &o).unwrap();
            let back = io::read_from_bytes(&b, Format::Vtu).unwrap_or_else(|e| panic!("{o:?}: {e}"));
            assert_eq!(back, d, "{o:?}");
        }
    }
}

#[test]
fn vti_round_trip_random_images() {
    let mut r = Rng::new(3);
    for _ in 0..40 {
        let d = Dataset::Image(random_image(&mut r));
        for o in xml_options() {
            let b = io::to_bytes(&d, Format::Vti, &o).unwrap();
            let back = io::read_from_bytes(&b, Format::Vti).unwrap_or_else(|e| panic!("{o:?}: {e}"));
            assert_eq!(back, d, "{o:?}");
        }
    }
}

#[test]
fn legacy_round_trip_all_kinds() {
    let mut r = Rng::new(4);
    for _ in 0..40 {
        for d in [
            Dataset::PolyData(random_surface(&mut r)),
            Dataset::Unstructured(random_grid(&mut r)),
            Dataset::Image(random_image(&mut r)),
        ] {
            for o in legacy_options() {
                let b = io::to_bytes(&d, Format::LegacyVtk, &o).unwrap();
                let back = io::read_from_bytes(&b, Format::LegacyVtk).unwrap_or_else(|e| panic!("{o:?}: {e}"));
                assert_eq!(back, d, "{:?}", o.encoding);
            }
        }
    }
}

#[test]
fn stl_round_trip_ascii_and_binary() {
    let mut r = Rng::new(5);
    for _ in 0..20 {
        // STL stores Float32 corners and welds equal coordinates: use distinct Float32 points, all referenced.
        let n = 3 + r.below(30);
        let pts = random_points(&mut r, n, CoordType::Float32);
        let mut tris: Vec<[u32; 3]> = (0..n as u32 - 2).map(|i| [i, i + 1, i + 2]).collect();
        for _ in 0..r.below(20) {
            tris.push([r.below(n) as u32, r.below(n) as u32, r.below(n) as u32]);
        }
        let s = TriSurface { points: pts, triangles: tris, coord_type: CoordType::Float32, ..Default::default() };
        for o in legacy_options() {
            let b = io::to_bytes(&Dataset::PolyData(s.clone()), Format::Stl, &o).unwrap();
            let Dataset::PolyData(back) = io::read_from_bytes(&b, Format::Stl).unwrap() else { panic!() };
            assert_eq!(back, s, "{:?}", o.encoding);
        }
    }
}

#[test]
fn inp_round_trip_with_materials_and_data() {
    let mut r = Rng::new(6);
    let kinds = [
        CellKind::Vertex,
        CellKind::Line,
        CellKind::Triangle,
        CellKind::Quad,
        CellKind::Tetra,
        CellKind::Hexahedron,
        CellKind::Wedge,
        CellKind::Pyramid,
    ];
    for _ in 0..30 {
        let n = 1 + r.below(30);
        let mut g = UnstructuredGrid {
            points: random_points(&mut r, n, CoordType::Float64),
            offsets: vec![0],
            ..Default::default()
        };
        for _ in 0..r.below(40) {
            let k = kinds[r.below(kinds.len())];
            let nodes: Vec<u32> = (0..k.node_count().unwrap()).map(|_| r.below(n) as u32).collect();
            g.push_cell(k, &nodes);
        }
        let mats: Vec<i32> = (0..g.num_cells()).map(|_| [10, 17, 18, 20, -3][r.below(5)]).collect();
        g.cell_data.arrays.push(DataArray::int32(inp::MATERIAL_ARRAY, mats));
        g.point_data = random_attrs(&mut r, "node", n);
        let extra = random_attrs(&mut r, "cell", g.num_cells());
        g.cell_data.arrays.extend(extra.arrays);
        for data_sections in [false, true] {
            let o = WriteOptions { ucd_data_sections: data_sections, ..Default::default() };
            let b = io::to_bytes(&Dataset::Unstructured(g.clone()), Format::Inp, &o).unwrap();
            let Dataset::Unstructured(back) = io::read_from_bytes(&b, Format::Inp).unwrap() else { panic!() };
            assert_eq!(back.points, g.points);
            assert_eq!(back.kinds, g.kinds);
            assert_eq!(back.offsets, g.offsets);
            assert_eq!(back.connectivity, g.connectivity);
            assert_eq!(back.cell_data.arrays[0], g.cell_data.arrays[0]);
            if data_sections {
                // Data sections carry values as numbers; compare as f64 (what the format can say).
                let same = |a: &Attributes, b: &Attributes| {
                    assert_eq!(a.arrays.len(), b.arrays.len());
                    for (x, y) in a.arrays.iter().zip(&b.arrays) {
                        assert_eq!((&x.name, x.components), (&y.name, y.components));
                        assert_eq!(x.values.to_f64_vec(), y.values.to_f64_vec(), "{}", x.name);
                    }
                };
                same(&back.point_data, &g.point_data);
                let g_rest = Attributes { arrays: g.cell_data.arrays[1..].to_vec() };
                let b_rest = Attributes { arrays: back.cell_data.arrays[1..].to_vec() };
                same(&b_rest, &g_rest);
            } else {
                assert!(back.point_data.is_empty());
                assert_eq!(back.cell_data.arrays.len(), 1);
            }
        }
    }
}

#[test]
fn inp_writer_needs_material_or_default() {
    let m = random_tets(&mut Rng::new(7), 10, 5);
    let d = Dataset::Unstructured(m.to_grid());
    let e = io::to_bytes(&d, Format::Inp, &WriteOptions::default()).unwrap_err();
    assert_eq!(e.code(), "geom.io.invalid_data");
    assert!(e.to_string().contains("MaterialIds"), "{e}");
    let o = WriteOptions { default_material: Some(10), ..Default::default() };
    let b = io::to_bytes(&d, Format::Inp, &o).unwrap();
    let text = String::from_utf8(b).unwrap();
    assert!(text.starts_with("10 5 0 0 0\n"));
    assert_eq!(text.lines().filter(|l| l.contains(" 10 tet ")).count(), 5);
}

#[test]
fn files_on_disk_round_trip_through_every_extension() {
    let dir = tempfile::tempdir().unwrap();
    let mut r = Rng::new(8);
    let s = random_surface(&mut r);
    let g = random_grid(&mut r);
    let im = random_image(&mut r);
    let m = random_tets(&mut r, 20, 30);
    for ext in ["vtp", "vtk"] {
        let p = dir.path().join(format!("s.{ext}"));
        io::write_surface(&p, &s, &WriteOptions::default()).unwrap();
        assert_eq!(io::read_surface(&p).unwrap(), s);
    }
    for ext in ["vtu", "vtk"] {
        let p = dir.path().join(format!("g.{ext}"));
        io::write_grid(&p, &g, &WriteOptions::default()).unwrap();
        assert_eq!(io::read_grid(&p).unwrap(), g);
        let p = dir.path().join(format!("t.{ext}"));
        io::write_tet_mesh(&p, &m, &WriteOptions::default()).unwrap();
        assert_eq!(io::read_tet_mesh(&p).unwrap(), m);
    }
    for ext in ["vti", "vtk"] {
        let p = dir.path().join(format!("i.{ext}"));
        io::write_image(&p, &im, &WriteOptions::default()).unwrap();
        assert_eq!(io::read_image(&p).unwrap(), im);
    }
    // A surface written as .vtu comes back as the same surface.
    let p = dir.path().join("s.vtu");
    io::write_surface(&p, &s, &WriteOptions::default()).unwrap();
    assert_eq!(io::read_surface(&p).unwrap(), s);
    // Wrong kinds are refused before anything is written.
    let p = dir.path().join("i.vtu");
    let e = io::write_image(&p, &im, &WriteOptions::default()).unwrap_err();
    assert_eq!(e.code(), "geom.io.wrong_kind");
    assert!(!p.exists());
    let p = dir.path().join("x.obj");
    assert_eq!(io::write_surface(&p, &s, &WriteOptions::default()).unwrap_err().code(), "geom.io.unknown_format");
}

#[test]
fn pvtu_and_pvd_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let mut r = Rng::new(9);
    let mut pieces = Vec::new();
    for _ in 0..3 {
        let mut m = random_tets(&mut r, 12, 7).to_grid();
        m.point_data.arrays.push(DataArray::float64("u0", (0..12).map(|i| i as f64 * 0.5).collect()));
        m.cell_data.arrays.push(DataArray::int32("Material Id", vec![10; 7]));
        pieces.push(m);
    }
    let p = dir.path().join("sol.pvtu");
    let written = io::write_pvtu(&p, &pieces, &WriteOptions::default()).unwrap();
    assert_eq!(written.len(), 3);
    let merged = io::read_pvtu(&p).unwrap();
    assert_eq!(merged.points.len(), 36);
    assert_eq!(merged.num_cells(), 21);
    for (k, piece) in pieces.iter().enumerate() {
        for c in 0..7 {
            let want: Vec<u32> = piece.cell(c).iter().map(|&i| i + 12 * k as u32).collect();
            assert_eq!(merged.cell(7 * k + c), &want[..]);
        }
    }
    assert_eq!(
        merged.point_data.get("u0").unwrap().values.to_f64_vec()[12..24],
        pieces[1].point_data.arrays[0].values.to_f64_vec()[..]
    );
    let Dataset::Unstructured(via_read) = io::read(&p).unwrap() else { panic!() };
    assert_eq!(via_read, merged);

    let pvd = dir.path().join("series.pvd");
    let entries = vec![(0.0, "sol.pvtu".to_string()), (0.125, "a & b.vtu".to_string()), (1e-9, "c.vtu".into())];
    io::write_pvd(&pvd, &entries).unwrap();
    assert_eq!(io::read_pvd(&pvd).unwrap(), entries);
}

#[test]
fn writers_are_deterministic_across_thread_counts() {
    let mut r = Rng::new(10);
    let m = random_tets(&mut r, 3000, 20000);
    let d = Dataset::Unstructured(m.to_grid());
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    for o in [WriteOptions::default(), WriteOptions::with_encoding(Encoding::AppendedRaw), WriteOptions::ascii()] {
        for f in [Format::Vtu, Format::LegacyVtk] {
            let a = one.install(|| io::to_bytes(&d, f, &o).unwrap());
            let b = two.install(|| io::to_bytes(&d, f, &o).unwrap());
            let c = io::to_bytes(&d, f, &o).unwrap();
            assert!(a == b && b == c, "{f:?} {o:?}");
        }
    }
}

/// The zlib header of the first binary DataArray named `name` in an inline-binary VTK XML file.
fn zlib_header(xml: &str, name: &str) -> Vec<u64> {
    use base64::Engine;
    let start = xml.find(&format!("Name=\"{name}\"")).unwrap();
    let text_start = xml[start..].find('>').unwrap() + start + 1;
    let text = xml[text_start..].trim_start();
    // UInt64 header: 3 words = 24 bytes = 32 base64 characters, then nblocks more words.
    let first = base64::engine::general_purpose::STANDARD.decode(&text[..32]).unwrap();
    first.chunks(8).map(|c| u64::from_le_bytes(c.try_into().unwrap())).collect()
}

#[test]
fn zlib_arrays_of_exactly_32_and_64_kib() {
    // 8192 Int32 values = 32 KiB, 8192 Float64 = 64 KiB, 8192 Float32 points = 96 KiB: exact block multiples,
    // where VTK writes lastblocksize = 0 (the case vtkio dropped).
    let n = 8192;
    let mut r = Rng::new(11);
    let mut s = TriSurface {
        points: random_points(&mut r, n, CoordType::Float32),
        coord_type: CoordType::Float32,
        ..Default::default()
    };
    s.point_data.arrays.push(DataArray::int32("ids32k", (0..n as i32).collect()));
    s.point_data.arrays.push(DataArray::float64("vals64k", (0..n).map(|i| i as f64 * 0.25).collect()));
    s.verts.push((0..n as u32).collect());
    let d = Dataset::PolyData(s);
    let b = io::to_bytes(&d, Format::Vtp, &WriteOptions::default()).unwrap();
    let text = String::from_utf8(b.clone()).unwrap();
    assert_eq!(zlib_header(&text, "ids32k"), vec![1, 32768, 0]);
    assert_eq!(zlib_header(&text, "vals64k"), vec![2, 32768, 0]);
    assert_eq!(zlib_header(&text, "Points"), vec![3, 32768, 0]);
    assert_eq!(io::read_from_bytes(&b, Format::Vtp).unwrap(), d);
    for enc in [Encoding::AppendedRaw, Encoding::AppendedBase64] {
        for ht in [HeaderType::UInt32, HeaderType::UInt64] {
            let o = WriteOptions { encoding: enc, header_type: ht, ..Default::default() };
            let b = io::to_bytes(&d, Format::Vtp, &o).unwrap();
            assert_eq!(io::read_from_bytes(&b, Format::Vtp).unwrap(), d, "{enc:?} {ht:?}");
        }
    }
}

/// A ParaView-style file: appended raw, zlib, UInt64 header, empty Verts/Lines/Strips sections — built by hand
/// (not by our writer) so the reader is checked against VTK's layout, not against itself.
#[test]
fn paraview_style_appended_raw_with_empty_sections() {
    use std::io::Write;
    let pts: [f32; 12] = [0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.];
    let conn: [i64; 6] = [0, 1, 2, 0, 2, 3];
    let offs: [i64; 2] = [3, 6];
    let mut app: Vec<u8> = Vec::new();
    let mut offsets = Vec::new();
    let mut put = |raw: Vec<u8>, app: &mut Vec<u8>| {
        offsets.push(app.len());
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&raw).unwrap();
        let z = z.finish().unwrap();
        let nb: u64 = if raw.is_empty() { 0 } else { 1 };
        for w in [nb, 65536, raw.len() as u64 % 65536] {
            app.extend_from_slice(&w.to_le_bytes());
        }
        if nb == 1 {
            app.extend_from_slice(&(z.len() as u64).to_le_bytes());
            app.extend_from_slice(&z);
        }
    };
    put(pts.iter().flat_map(|v| v.to_le_bytes()).collect(), &mut app);
    for _ in 0..6 {
        put(Vec::new(), &mut app); // Verts, Lines, Strips: connectivity + offsets, all empty
    }
    put(conn.iter().flat_map(|v| v.to_le_bytes()).collect(), &mut app);
    put(offs.iter().flat_map(|v| v.to_le_bytes()).collect(), &mut app);
    let o = &offsets;
    let mut f = format!(
        r#"<?xml version="1.0"?>
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64" compressor="vtkZLibDataCompressor">
  <PolyData>
    <Piece NumberOfPoints="4" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="2">
      <PointData>
      </PointData>
      <CellData>
      </CellData>
      <Points>
        <DataArray type="Float32" Name="Points" NumberOfComponents="3" format="appended" RangeMin="0" RangeMax="1" offset="{}"/>
      </Points>
      <Verts>
        <DataArray type="Int64" Name="connectivity" format="appended" RangeMin="" RangeMax="" offset="{}"/>
        <DataArray type="Int64" Name="offsets" format="appended" RangeMin="" RangeMax="" offset="{}"/>
      </Verts>
      <Lines>
        <DataArray type="Int64" Name="connectivity" format="appended" offset="{}"/>
        <DataArray type="Int64" Name="offsets" format="appended" offset="{}"/>
      </Lines>
      <Strips>
        <DataArray type="Int64" Name="connectivity" format="appended" offset="{}"/>
        <DataArray type="Int64" Name="offsets" format="appended" offset="{}"/>
      </Strips>
      <Polys>
        <DataArray type="Int64" Name="connectivity" format="appended" offset="{}"/>
        <DataArray type="Int64" Name="offsets" format="appended" offset="{}"/>
      </Polys>
    </Piece>
  </PolyData>
  <AppendedData encoding="raw">
   _"#,
        o[0], o[1], o[2], o[3], o[4], o[5], o[6], o[7], o[8]
    )
    .into_bytes();
    f.extend_from_slice(&app);
    f.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
    let Dataset::PolyData(s) = io::read_from_bytes(&f, Format::Vtp).unwrap() else { panic!() };
    assert_eq!(s.points.len(), 4);
    assert_eq!(s.points[3], P3::new(0.0, 0.0, 1.0));
    assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert!(s.verts.is_empty() && s.lines.is_empty());
    assert_eq!(s.coord_type, CoordType::Float32);
}

#[test]
fn strips_and_polygons_become_triangles_with_repeated_cell_data() {
    let xml = r#"<?xml version="1.0"?>
<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">
  <PolyData>
    <Piece NumberOfPoints="5" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="1" NumberOfPolys="1">
      <CellData>
        <DataArray type="Int32" Name="label" format="ascii">7 9</DataArray>
      </CellData>
      <Points>
        <DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 1 1 0 0 1 0 2 2 0</DataArray>
      </Points>
      <Polys>
        <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
        <DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
      </Polys>
      <Strips>
        <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 4</DataArray>
        <DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
      </Strips>
    </Piece>
  </PolyData>
</VTKFile>
"#;
    let Dataset::PolyData(s) = io::read_from_bytes(xml.as_bytes(), Format::Vtp).unwrap() else { panic!() };
    assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2], [2, 1, 4]]);
    assert_eq!(s.cell_data.get("label").unwrap().values, ArrayValues::Int32(vec![7, 7, 9, 9]));
}
