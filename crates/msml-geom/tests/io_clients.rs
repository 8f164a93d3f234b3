//! Real clients: files written by msml-geom are read by Python meshio and by the VTK Python package
//! (`tests/python/meshio_check.py`, run from the repository root) with identical points, cells and arrays.
//! meshio cannot read `.vtp`/`.vti`/legacy POLYDATA, so those go through VTK; `.vtu` and legacy
//! UNSTRUCTURED_GRID go through both; the `.inp` data goes through meshio's AVS-UCD reader (as `.avs`).
//! Needs `python3` with `meshio vtk numpy` (CI installs them); a missing client fails the test.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use msml_geom::io::{self, inp, Compression, Encoding, HeaderType, WriteOptions};
use msml_geom::*;
use serde_json::Value;

fn repo_root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn run_clients(specs: &[(String, PathBuf)]) -> Vec<Value> {
    let mut cmd = Command::new("python3");
    cmd.current_dir(repo_root()).arg("tests/python/meshio_check.py");
    for (reader, p) in specs {
        cmd.arg(format!("{reader}:{}", p.display()));
    }
    let out = cmd.output().expect("python3 must be installed (pip install meshio vtk numpy)");
    assert!(out.status.success(), "meshio_check.py failed: {}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON from meshio_check.py");
    let list = v.as_array().unwrap().clone();
    assert_eq!(list.len(), specs.len());
    list
}

fn numpy_name(t: ScalarType) -> &'static str {
    match t {
        ScalarType::Int8 => "int8",
        ScalarType::UInt8 => "uint8",
        ScalarType::Int16 => "int16",
        ScalarType::UInt16 => "uint16",
        ScalarType::Int32 => "int32",
        ScalarType::UInt32 => "uint32",
        ScalarType::Int64 => "int64",
        ScalarType::UInt64 => "uint64",
        ScalarType::Float32 => "float32",
        ScalarType::Float64 => "float64",
    }
}

fn meshio_name(k: CellKind) -> &'static str {
    match k {
        CellKind::Vertex => "vertex",
        CellKind::Line => "line",
        CellKind::Triangle => "triangle",
        CellKind::Quad => "quad",
        CellKind::Tetra => "tetra",
        CellKind::Hexahedron => "hexahedron",
        CellKind::Wedge => "wedge",
        CellKind::Pyramid => "pyramid",
        CellKind::QuadraticTetra => "tetra10",
        CellKind::QuadraticTriangle => "triangle6",
        other => panic!("no meshio twin used for {other:?}"),
    }
}

fn check_points(v: &Value, pts: &[P3], what: &str) {
    let got = v["points"].as_array().unwrap();
    assert_eq!(got.len(), pts.len(), "{what}: point count");
    for (g, p) in got.iter().zip(pts) {
        let g: Vec<f64> = g.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(g, vec![p.x, p.y, p.z], "{what}: point");
    }
}

/// `exact_type`: the client reports the array's own type (VTK, meshio on VTK files); false for `.avs` data.
fn check_attrs(v: &Value, a: &Attributes, what: &str, exact_type: bool) {
    let obj = v.as_object().unwrap();
    for arr in &a.arrays {
        let g =
            obj.get(&arr.name).unwrap_or_else(|| panic!("{what}: array '{}' missing; has {:?}", arr.name, obj.keys()));
        if exact_type {
            assert_eq!(
                g["dtype"].as_str().unwrap(),
                numpy_name(arr.values.scalar_type()),
                "{what}: {} dtype",
                arr.name
            );
        }
        assert_eq!(g["ncomp"].as_u64().unwrap() as usize, arr.components, "{what}: {} components", arr.name);
        let vals = g["values"].as_array().unwrap();
        assert_eq!(vals.len(), arr.values.len(), "{what}: {} length", arr.name);
        for (i, x) in vals.iter().enumerate() {
            let same = match &arr.values {
                ArrayValues::UInt64(u) => x.as_u64() == Some(u[i]) || x.as_f64() == Some(u[i] as f64),
                ArrayValues::Float32(_) | ArrayValues::Float64(_) => x.as_f64() == Some(arr.values.get_f64(i)),
                _ => x.as_i64() == Some(arr.values.get_i64(i)) || x.as_f64() == Some(arr.values.get_f64(i)),
            };
            assert!(same, "{what}: {}[{i}] = {x}, wrote {}", arr.name, arr.values.get_f64(i));
        }
    }
}

fn cells_of(v: &Value) -> Vec<(Value, Vec<u32>)> {
    v["cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c[0].clone(), c[1].as_array().unwrap().iter().map(|i| i.as_u64().unwrap() as u32).collect()))
        .collect()
}

fn check_grid_vtk(v: &Value, g: &UnstructuredGrid, what: &str) {
    check_points(v, &g.points, what);
    let cells = cells_of(v);
    assert_eq!(cells.len(), g.num_cells(), "{what}: cell count");
    for (i, (t, ids)) in cells.iter().enumerate() {
        assert_eq!(t.as_u64().unwrap() as u8, g.kinds[i].vtk_type(), "{what}: cell {i} type");
        assert_eq!(&ids[..], g.cell(i), "{what}: cell {i}");
    }
    check_attrs(&v["point_data"], &g.point_data, what, true);
    check_attrs(&v["cell_data"], &g.cell_data, what, true);
}

fn check_grid_meshio(v: &Value, g: &UnstructuredGrid, what: &str) {
    check_points(v, &g.points, what);
    let cells = cells_of(v);
    assert_eq!(cells.len(), g.num_cells(), "{what}: cell count");
    for (i, (t, ids)) in cells.iter().enumerate() {
        assert_eq!(t.as_str().unwrap(), meshio_name(g.kinds[i]), "{what}: cell {i} type");
        // meshio stores wedges in gmsh order and documents the permutation [0, 2, 1, 3, 5, 4] from VTK.
        let want: Vec<u32> = if g.kinds[i] == CellKind::Wedge {
            [0, 2, 1, 3, 5, 4].iter().map(|&k| g.cell(i)[k]).collect()
        } else {
            g.cell(i).to_vec()
        };
        assert_eq!(ids, &want, "{what}: cell {i}");
    }
    check_attrs(&v["point_data"], &g.point_data, what, true);
    check_attrs(&v["cell_data"], &g.cell_data, what, true);
}

fn check_surface_vtk(v: &Value, s: &TriSurface, what: &str) {
    check_points(v, &s.points, what);
    let cells = cells_of(v);
    assert_eq!(cells.len(), s.num_cells(), "{what}: cell count");
    let mut i = 0;
    for c in &s.verts {
        assert_eq!(cells[i].0.as_u64().unwrap(), if c.len() == 1 { 1 } else { 2 });
        assert_eq!(&cells[i].1, c, "{what}: vert {i}");
        i += 1;
    }
    for c in &s.lines {
        assert_eq!(cells[i].0.as_u64().unwrap(), if c.len() == 2 { 3 } else { 4 });
        assert_eq!(&cells[i].1, c, "{what}: line {i}");
        i += 1;
    }
    for t in &s.triangles {
        assert_eq!(cells[i].0.as_u64().unwrap(), 5);
        assert_eq!(&cells[i].1[..], &t[..], "{what}: triangle {i}");
        i += 1;
    }
    check_attrs(&v["point_data"], &s.point_data, what, true);
    check_attrs(&v["cell_data"], &s.cell_data, what, true);
}

fn check_image_vtk(v: &Value, im: &ImageData, what: &str) {
    let dims: Vec<usize> = v["dims"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect();
    assert_eq!(dims, im.dims.to_vec(), "{what}: dims");
    let f3 = |k: &str| -> Vec<f64> { v[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    assert_eq!(f3("origin"), im.origin.to_vec(), "{what}: origin");
    assert_eq!(f3("spacing"), im.spacing.to_vec(), "{what}: spacing");
    check_attrs(&v["point_data"], &im.point_data, what, true);
}

/// Random arrays restricted to what every client names the same way (no blanks; meshio's legacy reader
/// does not decode VTK's %20).
fn client_attrs(r: &mut Rng, prefix: &str, n: usize) -> Attributes {
    let mut a = random_attrs(r, prefix, n);
    for (i, x) in a.arrays.iter_mut().enumerate() {
        x.name = format!("{prefix}_{i}");
    }
    a
}

fn client_grid(r: &mut Rng, with_quadratic: bool) -> UnstructuredGrid {
    let n = 30 + r.below(30);
    let ct = random_coord_type(r);
    let mut g =
        UnstructuredGrid { points: random_points(r, n, ct), coord_type: ct, offsets: vec![0], ..Default::default() };
    let mut kinds = vec![
        CellKind::Vertex,
        CellKind::Line,
        CellKind::Triangle,
        CellKind::Quad,
        CellKind::Tetra,
        CellKind::Hexahedron,
        CellKind::Wedge,
        CellKind::Pyramid,
    ];
    if with_quadratic {
        kinds.extend([CellKind::QuadraticTetra, CellKind::QuadraticTriangle]);
    }
    for _ in 0..40 + r.below(40) {
        let k = kinds[r.below(kinds.len())];
        let nodes: Vec<u32> = (0..k.node_count().unwrap()).map(|_| r.below(n) as u32).collect();
        g.push_cell(k, &nodes);
    }
    g.point_data = client_attrs(r, "pd", n);
    g.cell_data = client_attrs(r, "cd", g.num_cells());
    g.point_data.arrays.push(DataArray::int32("VertexIDs", (0..n as i32).map(|i| i % 19).collect()));
    g.cell_data.arrays.push(DataArray::vectors("normal", &vec![V3::new(0.0, 0.25, -1.5); g.num_cells()]));
    g
}

#[test]
fn meshio_and_vtk_read_what_we_write() {
    let dir = tempfile::tempdir().unwrap();
    // MSML_IO_KEEP_DIR=1 keeps the written files for inspection after a failure.
    let d: PathBuf = if std::env::var_os("MSML_IO_KEEP_DIR").is_some() { dir.keep() } else { dir.path().to_path_buf() };
    let d = d.as_path();
    let mut r = Rng::new(42);
    let mut specs: Vec<(String, PathBuf)> = Vec::new();
    enum Expect {
        GridVtk(UnstructuredGrid),
        GridMeshio(UnstructuredGrid),
        SurfVtk(TriSurface),
        ImageVtk(ImageData),
        Avs(UnstructuredGrid),
        Stl(TriSurface),
    }
    let mut expect: Vec<(String, Expect)> = Vec::new();
    let all_xml = [
        WriteOptions::default(),
        WriteOptions::ascii(),
        WriteOptions { encoding: Encoding::AppendedRaw, ..Default::default() },
        WriteOptions {
            encoding: Encoding::AppendedRaw,
            compression: Compression::None,
            header_type: HeaderType::UInt32,
            ..Default::default()
        },
        WriteOptions { encoding: Encoding::AppendedBase64, header_type: HeaderType::UInt32, ..Default::default() },
        WriteOptions { encoding: Encoding::Binary, compression: Compression::None, ..Default::default() },
        WriteOptions { block_size: 100, ..Default::default() },
    ];
    let add =
        |specs: &mut Vec<(String, PathBuf)>, reader: &str, p: &Path, e: Expect, expect: &mut Vec<(String, Expect)>| {
            specs.push((reader.to_string(), p.to_path_buf()));
            expect.push((format!("{reader}:{}", p.file_name().unwrap().to_string_lossy()), e));
        };
    for (k, o) in all_xml.iter().enumerate() {
        // .vtu through meshio and VTK.
        let g = client_grid(&mut r, true);
        let p = d.join(format!("grid{k}.vtu"));
        io::write_grid(&p, &g, o).unwrap();
        add(&mut specs, "meshio", &p, Expect::GridMeshio(g.clone()), &mut expect);
        add(&mut specs, "vtk", &p, Expect::GridVtk(g), &mut expect);
        // .vtp through VTK (meshio has no polydata reader).
        let mut s = random_surface(&mut r);
        s.point_data.arrays.push(DataArray::int32("VertexIDs", (0..s.points.len() as i32).collect()));
        s.cell_data
            .arrays
            .push(DataArray::int32("Material Id", (0..s.num_cells() as i32).map(|i| 17 + i % 3).collect()));
        let p = d.join(format!("surf{k}.vtp"));
        io::write_surface(&p, &s, o).unwrap();
        add(&mut specs, "vtk", &p, Expect::SurfVtk(s), &mut expect);
        // .vti through VTK.
        let im = random_image(&mut r);
        let p = d.join(format!("image{k}.vti"));
        io::write_image(&p, &im, o).unwrap();
        add(&mut specs, "vtk", &p, Expect::ImageVtk(im), &mut expect);
    }
    // vtkio's failure cases: exact 32 KiB / 64 KiB zlib arrays, appended raw, empty Verts/Strips.
    {
        let n = 8192;
        let mut s = TriSurface {
            points: random_points(&mut r, n, CoordType::Float32),
            coord_type: CoordType::Float32,
            ..Default::default()
        };
        s.point_data.arrays.push(DataArray::int32("ids32k", (0..n as i32).collect()));
        s.point_data.arrays.push(DataArray::float64("vals64k", (0..n).map(|i| i as f64 / 3.0).collect()));
        s.triangles = (0..n as u32 - 2).map(|i| [i, i + 1, i + 2]).collect();
        for (k, o) in [WriteOptions::default(), WriteOptions::with_encoding(Encoding::AppendedRaw)].iter().enumerate() {
            let p = d.join(format!("exact32k_{k}.vtp"));
            io::write_surface(&p, &s, o).unwrap();
            add(&mut specs, "vtk", &p, Expect::SurfVtk(s.clone()), &mut expect);
        }
    }
    // Legacy .vtk: grids through meshio and VTK, polydata and images through VTK.
    for (k, o) in [WriteOptions::default(), WriteOptions::ascii()].iter().enumerate() {
        let g = client_grid(&mut r, false);
        let p = d.join(format!("grid{k}.vtk"));
        io::write_grid(&p, &g, o).unwrap();
        add(&mut specs, "meshio", &p, Expect::GridMeshio(g.clone()), &mut expect);
        add(&mut specs, "vtk", &p, Expect::GridVtk(g), &mut expect);
        let mut s = random_surface(&mut r);
        for (i, x) in s.point_data.arrays.iter_mut().enumerate() {
            x.name = format!("pd_{i}");
        }
        s.cell_data.arrays.push(DataArray::int32("Material Id", vec![20; s.num_cells()]));
        let p = d.join(format!("surf{k}.vtk"));
        io::write_surface(&p, &s, o).unwrap();
        add(&mut specs, "vtk", &p, Expect::SurfVtk(s), &mut expect);
        let im = random_image(&mut r);
        let p = d.join(format!("image{k}.vtk"));
        io::write_image(&p, &im, o).unwrap();
        add(&mut specs, "vtk", &p, Expect::ImageVtk(im), &mut expect);
    }
    // .inp data through meshio's AVS-UCD reader.
    {
        let mut g = client_grid(&mut r, false);
        g.point_data.arrays.retain(|a| a.components == 1);
        g.cell_data.arrays.clear();
        g.cell_data.arrays.push(DataArray::int32(
            inp::MATERIAL_ARRAY,
            (0..g.num_cells() as i32).map(|i| [10, 17, 18, 20][i as usize % 4]).collect(),
        ));
        let p = d.join("mesh.inp");
        io::write_grid(&p, &g, &WriteOptions { ucd_data_sections: true, ..Default::default() }).unwrap();
        let avs = d.join("mesh.avs");
        std::fs::copy(&p, &avs).unwrap();
        add(&mut specs, "meshio", &avs, Expect::Avs(g), &mut expect);
    }
    // .pvtu (pieces + index) through VTK's parallel reader: the pieces arrive concatenated, like ours.
    {
        let pieces: Vec<UnstructuredGrid> = (0..3)
            .map(|_| {
                let mut g = random_tets(&mut r, 20, 15).to_grid();
                g.point_data.arrays.push(DataArray::float64("u0", (0..20).map(|i| i as f64 * 0.125).collect()));
                g.cell_data.arrays.push(DataArray::int32("Material Id", vec![10; 15]));
                g
            })
            .collect();
        let p = d.join("solution.pvtu");
        io::write_pvtu(&p, &pieces, &WriteOptions::default()).unwrap();
        let merged = io::read_pvtu(&p).unwrap();
        assert_eq!(merged.num_cells(), 45);
        add(&mut specs, "vtk", &p, Expect::GridVtk(merged), &mut expect);
    }
    // STL through VTK.
    for (k, o) in [WriteOptions::default(), WriteOptions::ascii()].iter().enumerate() {
        let n = 40;
        let pts = random_points(&mut r, n, CoordType::Float32);
        let tris: Vec<[u32; 3]> = (0..n as u32 - 2).map(|i| [i, i + 1, i + 2]).collect();
        let s = TriSurface { points: pts, triangles: tris, coord_type: CoordType::Float32, ..Default::default() };
        let p = d.join(format!("surf{k}.stl"));
        io::write_surface(&p, &s, o).unwrap();
        add(&mut specs, "vtk", &p, Expect::Stl(s), &mut expect);
    }

    let got = run_clients(&specs);
    assert_eq!(got.len(), expect.len());
    for (v, (what, e)) in got.iter().zip(&expect) {
        match e {
            Expect::GridVtk(g) => check_grid_vtk(v, g, what),
            Expect::GridMeshio(g) => check_grid_meshio(v, g, what),
            Expect::SurfVtk(s) => check_surface_vtk(v, s, what),
            Expect::ImageVtk(im) => check_image_vtk(v, im, what),
            Expect::Avs(g) => {
                check_points(v, &g.points, what);
                let cells = cells_of(v);
                assert_eq!(cells.len(), g.num_cells());
                for (i, (t, ids)) in cells.iter().enumerate() {
                    assert_eq!(t.as_str().unwrap(), meshio_name(g.kinds[i]), "{what}: cell {i}");
                    // meshio assumes AVS node order and permutes on reading; HiFlow3 files are in VTK order.
                    let perm: &[usize] = match g.kinds[i] {
                        CellKind::Tetra => &[0, 1, 3, 2],
                        CellKind::Pyramid => &[1, 2, 3, 4, 0],
                        CellKind::Wedge => &[3, 4, 5, 0, 1, 2],
                        CellKind::Hexahedron => &[4, 5, 6, 7, 0, 1, 2, 3],
                        _ => &[0, 1, 2, 3][..g.cell(i).len()],
                    };
                    let want: Vec<u32> = perm.iter().map(|&k| g.cell(i)[k]).collect();
                    assert_eq!(ids, &want, "{what}: cell {i}");
                }
                let mat = &v["cell_data"]["avsucd:material"]["values"];
                let mat: Vec<i64> = mat.as_array().unwrap().iter().map(|x| x.as_i64().unwrap()).collect();
                assert_eq!(mat, g.cell_data.arrays[0].values.to_i64_vec(), "{what}: materials");
                check_attrs(&v["point_data"], &g.point_data, what, false);
            }
            Expect::Stl(s) => {
                let pts = v["points"].as_array().unwrap();
                let cells = cells_of(v);
                assert_eq!(cells.len(), s.triangles.len(), "{what}: triangles");
                for (c, t) in cells.iter().zip(&s.triangles) {
                    for k in 0..3 {
                        let g: Vec<f64> =
                            pts[c.1[k] as usize].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                        let p = s.points[t[k] as usize];
                        assert_eq!(g, vec![p.x, p.y, p.z], "{what}");
                    }
                }
            }
        }
    }
}

/// The shared CGAL mesh, read by us and written as `.vtu` and legacy `.vtk`, passes the shared VTK checker
/// (`shared/tools/vtkcheck.py tets`) with the documented counts and volume (mvr-algorithms.md §4); the
/// segmentation written as `.vtp` reads there with its counts.
#[test]
fn shared_vtkcheck_accepts_our_copies_of_the_p0067_files() {
    let shared = repo_root().join("../shared");
    let m = io::read_tet_mesh(&shared.join("data/mitral/P0067/msml-reference/mvVolumeMesh3D_CGAL.vtk")).unwrap();
    let s = io::read_surface(&shared.join("data/mitral/P0067/segmentation.vtp")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let seg = dir.path().join("segmentation.vtp");
    io::write_surface(&seg, &s, &WriteOptions::default()).unwrap();
    let run = |args: &[&str]| {
        let out = Command::new("python3")
            .current_dir(repo_root())
            .arg(shared.join("tools/vtkcheck.py"))
            .args(args)
            .output()
            .expect("python3 with vtk numpy");
        assert!(out.status.success(), "vtkcheck {args:?}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8(out.stdout).unwrap()
    };
    for (ext, o) in [("vtu", WriteOptions::default()), ("vtk", WriteOptions::default()), ("vtu", WriteOptions::ascii())]
    {
        let p = dir.path().join(format!("cgal.{ext}"));
        io::write_tet_mesh(&p, &m, &o).unwrap();
        let line = run(&["tets", p.to_str().unwrap()]);
        assert!(line.starts_with("tets=69168 points=22142 min_signed_volume="), "{line}");
        assert!(line.contains(" volume=1080.1"), "{line}");
    }
    let line = run(&["readable", seg.to_str().unwrap()]);
    assert_eq!(line.trim(), "segmentation.vtp 4950 9408");
}
