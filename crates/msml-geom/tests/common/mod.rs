//! Deterministic random meshes for the I/O tests (a tiny xorshift generator: no test depends on OS entropy).
#![allow(dead_code)]

use msml_geom::*;

/// xorshift64* — small, deterministic, good enough for test data.
pub struct Rng(pub u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A coordinate-like value with a wide spread of magnitudes and signs.
    pub fn coord(&mut self) -> f64 {
        let m = [1e-7, 1e-3, 1.0, 100.0, 1e6][self.below(5)];
        (self.f64() - 0.5) * m
    }
}

/// A random array of a random type with `tuples` tuples.
pub fn random_array(r: &mut Rng, name: &str, tuples: usize) -> DataArray {
    let comps = [1, 1, 3, 2, 9][r.below(5)];
    let n = tuples * comps;
    let values = match r.below(10) {
        0 => ArrayValues::Int8((0..n).map(|_| r.next_u64() as i8).collect()),
        1 => ArrayValues::UInt8((0..n).map(|_| r.next_u64() as u8).collect()),
        2 => ArrayValues::Int16((0..n).map(|_| r.next_u64() as i16).collect()),
        3 => ArrayValues::UInt16((0..n).map(|_| r.next_u64() as u16).collect()),
        4 => ArrayValues::Int32((0..n).map(|_| r.next_u64() as i32).collect()),
        5 => ArrayValues::UInt32((0..n).map(|_| r.next_u64() as u32).collect()),
        6 => ArrayValues::Int64((0..n).map(|_| r.next_u64() as i64).collect()),
        7 => ArrayValues::UInt64((0..n).map(|_| r.next_u64()).collect()),
        8 => ArrayValues::Float32((0..n).map(|_| r.coord() as f32).collect()),
        _ => ArrayValues::Float64((0..n).map(|_| r.coord()).collect()),
    };
    DataArray::new(name, comps, values)
}

pub fn random_attrs(r: &mut Rng, prefix: &str, tuples: usize) -> Attributes {
    let k = r.below(4);
    Attributes { arrays: (0..k).map(|i| random_array(r, &format!("{prefix} {i}"), tuples)).collect() }
}

pub fn random_points(r: &mut Rng, n: usize, ct: CoordType) -> Vec<P3> {
    (0..n)
        .map(|_| {
            let mut p = P3::new(r.coord(), r.coord(), r.coord());
            if ct == CoordType::Float32 {
                p = P3::new(p.x as f32 as f64, p.y as f32 as f64, p.z as f32 as f64);
            }
            p
        })
        .collect()
}

pub fn random_coord_type(r: &mut Rng) -> CoordType {
    if r.below(2) == 0 {
        CoordType::Float32
    } else {
        CoordType::Float64
    }
}

/// Random polydata with verts, lines and triangles (any may be empty).
pub fn random_surface(r: &mut Rng) -> TriSurface {
    let ct = random_coord_type(r);
    let n = 1 + r.below(40);
    let mut s = TriSurface { points: random_points(r, n, ct), coord_type: ct, ..Default::default() };
    for _ in 0..r.below(3) {
        let k = 1 + r.below(3);
        s.verts.push((0..k).map(|_| r.below(n) as u32).collect());
    }
    for _ in 0..r.below(3) {
        let k = 2 + r.below(6);
        s.lines.push((0..k).map(|_| r.below(n) as u32).collect());
    }
    for _ in 0..r.below(60) {
        s.triangles.push([r.below(n) as u32, r.below(n) as u32, r.below(n) as u32]);
    }
    s.point_data = random_attrs(r, "pd", n);
    s.cell_data = random_attrs(r, "cd", s.num_cells());
    s
}

/// A random mixed grid with every fixed-size cell kind and poly-lines.
pub fn random_grid(r: &mut Rng) -> UnstructuredGrid {
    let ct = random_coord_type(r);
    let n = 1 + r.below(40);
    let mut g =
        UnstructuredGrid { points: random_points(r, n, ct), coord_type: ct, offsets: vec![0], ..Default::default() };
    let kinds = [
        CellKind::Vertex,
        CellKind::Line,
        CellKind::PolyLine,
        CellKind::Triangle,
        CellKind::Quad,
        CellKind::Tetra,
        CellKind::Hexahedron,
        CellKind::Wedge,
        CellKind::Pyramid,
        CellKind::QuadraticTetra,
        CellKind::QuadraticTriangle,
        CellKind::PolyVertex,
    ];
    for _ in 0..r.below(50) {
        let k = kinds[r.below(kinds.len())];
        let m = k.node_count().unwrap_or(2 + r.below(5));
        let nodes: Vec<u32> = (0..m).map(|_| r.below(n) as u32).collect();
        g.push_cell(k, &nodes);
    }
    g.point_data = random_attrs(r, "pd", n);
    g.cell_data = random_attrs(r, "cd", g.num_cells());
    g
}

/// A random image with a few arrays.
pub fn random_image(r: &mut Rng) -> ImageData {
    let dims = [1 + r.below(6), 1 + r.below(5), 1 + r.below(4)];
    let mut im = ImageData {
        origin: [r.coord(), r.coord(), r.coord()],
        spacing: [0.1 + r.f64(), 0.25, 1.0 + r.f64()],
        dims,
        point_data: Attributes::default(),
    };
    let nv = im.num_voxels();
    im.point_data.arrays.push(random_array(r, "ImageScalars", nv));
    im.point_data.arrays.extend(random_attrs(r, "extra", nv).arrays);
    im
}

/// A random tet mesh (all tets with distinct nodes).
pub fn random_tets(r: &mut Rng, n: usize, t: usize) -> TetMesh {
    let mut m = TetMesh { points: random_points(r, n, CoordType::Float64), ..Default::default() };
    for _ in 0..t {
        let mut c = [0u32; 4];
        for i in 0..4 {
            loop {
                let v = r.below(n) as u32;
                if !c[..i].contains(&v) {
                    c[i] = v;
                    break;
                }
            }
        }
        m.tets.push(c);
    }
    m
}
