//! Mesh validation as a printable report.
//!
//! [`validate_surface`] and [`validate_tet_mesh`] never panic, even on meshes with out-of-range indices:
//! index checks run first and the geometric checks skip the cells they flagged. Each [`Finding`] carries a
//! stable code so operators and scripts can match on it:
//!
//! | code | severity | meaning |
//! |------|----------|---------|
//! | G101 | error    | point with NaN/inf coordinate |
//! | G102 | error    | cell index out of range |
//! | G103 | error    | cell repeats a vertex |
//! | G104 | error    | zero-area triangle (distinct vertices) |
//! | G105 | error    | zero-volume tet (distinct vertices) |
//! | G106 | error    | non-manifold edge (> 2 triangles) |
//! | G107 | info     | boundary edge (surface is open) |
//! | G108 | info     | more than one connected component |
//! | G109 | warning  | inconsistent orientation: two triangles traverse an edge in the same direction |
//! | G110 | warning  | closed surface with negative signed volume (inward normals) |
//! | G111 | error    | inverted tet (negative signed volume) |
//! | G112 | info     | unused point |
//! | G113 | error    | empty mesh (no cells) |

use std::fmt;

use crate::model::{TetMesh, TriSurface, P3};
use crate::topology::{components_by_edges, surface_signed_volume, tet_signed_volume, EdgeMap};

/// How serious a finding is. Only errors make [`MeshReport::is_ok`] false.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// A property worth knowing (open surface, several components).
    Info,
    /// Probably wrong, but queries still work.
    Warning,
    /// The mesh is unusable for simulation as is.
    Error,
}

/// The mesh entity a finding refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Entity {
    /// The mesh as a whole.
    Mesh,
    /// A point index.
    Point(u32),
    /// An edge (sorted vertex pair).
    Edge(u32, u32),
    /// A triangle index.
    Triangle(u32),
    /// A tet index.
    Tet(u32),
    /// A connected component (numbered by lowest cell index).
    Component(u32),
}

impl fmt::Display for Entity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Entity::Mesh => write!(f, "mesh"),
            Entity::Point(i) => write!(f, "point {i}"),
            Entity::Edge(a, b) => write!(f, "edge ({a},{b})"),
            Entity::Triangle(i) => write!(f, "triangle {i}"),
            Entity::Tet(i) => write!(f, "tet {i}"),
            Entity::Component(i) => write!(f, "component {i}"),
        }
    }
}

/// One problem (or notable property) of a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// Stable code, e.g. `G106`.
    pub code: &'static str,
    /// Severity of this kind of finding.
    pub severity: Severity,
    /// What it concerns.
    pub entity: Entity,
    /// Human-readable detail.
    pub message: String,
}

/// Summary figures gathered while validating.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshStats {
    /// Number of points.
    pub points: usize,
    /// Number of cells (triangles or tets).
    pub cells: usize,
    /// Boundary edges (surfaces) or boundary faces (tet meshes).
    pub boundary: usize,
    /// Non-manifold edges (surfaces) or faces shared by more than two tets (tet meshes).
    pub non_manifold: usize,
    /// Edge-connected components (surfaces) or face-connected components (tet meshes).
    pub components: usize,
    /// Signed volume \[mm³\] (surfaces: Σ a·(b×c)/6, meaningful when closed; tets: sum of tet volumes).
    pub signed_volume: f64,
}

/// Everything validation found, in a deterministic order (by code, then entity).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshReport {
    /// What was checked, e.g. `surface` or `tet mesh`.
    pub kind: &'static str,
    /// Summary figures.
    pub stats: MeshStats,
    /// All findings.
    pub findings: Vec<Finding>,
}

impl MeshReport {
    /// True when there are no error findings.
    pub fn is_ok(&self) -> bool {
        !self.findings.iter().any(|f| f.severity == Severity::Error)
    }
    /// Findings with code `code`.
    pub fn with_code<'a>(&'a self, code: &'a str) -> impl Iterator<Item = &'a Finding> + 'a {
        self.findings.iter().filter(move |f| f.code == code)
    }
    /// Number of findings with code `code`.
    pub fn count(&self, code: &str) -> usize {
        self.with_code(code).count()
    }
    /// Distinct codes present, sorted.
    pub fn codes(&self) -> Vec<&'static str> {
        let mut c: Vec<_> = self.findings.iter().map(|f| f.code).collect();
        c.dedup();
        c
    }
    fn push(&mut self, code: &'static str, severity: Severity, entity: Entity, message: String) {
        self.findings.push(Finding { code, severity, entity, message });
    }
    fn finish(mut self) -> Self {
        self.findings.sort_by(|a, b| a.code.cmp(b.code).then(a.entity.cmp(&b.entity)));
        self
    }
}

/// How many entities of each code [`MeshReport`]'s `Display` lists before summarising.
const SHOW: usize = 5;

impl fmt::Display for MeshReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.stats;
        writeln!(
            f,
            "{}: {} points, {} cells, {} boundary, {} non-manifold, {} component(s), signed volume {:.6}",
            self.kind, s.points, s.cells, s.boundary, s.non_manifold, s.components, s.signed_volume
        )?;
        if self.findings.is_empty() {
            return writeln!(f, "  no findings");
        }
        let mut i = 0;
        while i < self.findings.len() {
            let code = self.findings[i].code;
            let j = i + self.findings[i..].iter().take_while(|x| x.code == code).count();
            let sev = match self.findings[i].severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
                Severity::Info => "info",
            };
            writeln!(f, "  {code} {sev} ×{}:", j - i)?;
            for x in &self.findings[i..j.min(i + SHOW)] {
                writeln!(f, "    {}: {}", x.entity, x.message)?;
            }
            if j - i > SHOW {
                writeln!(f, "    … and {} more", j - i - SHOW)?;
            }
            i = j;
        }
        Ok(())
    }
}

fn finite(p: &P3) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

fn check_points(r: &mut MeshReport, points: &[P3]) {
    for (i, p) in points.iter().enumerate() {
        if !finite(p) {
            r.push("G101", Severity::Error, Entity::Point(i as u32), format!("coordinate ({}, {}, {})", p.x, p.y, p.z));
        }
    }
}

/// Check index range and repeats of every cell; returns the cells that are safe for geometry.
fn check_cells<const N: usize>(r: &mut MeshReport, cells: &[[u32; N]], n: usize, ent: fn(u32) -> Entity) -> Vec<bool> {
    cells
        .iter()
        .enumerate()
        .map(|(c, cell)| {
            if let Some(&bad) = cell.iter().find(|&&v| v as usize >= n) {
                r.push("G102", Severity::Error, ent(c as u32), format!("index {bad} ≥ {n} points"));
                return false;
            }
            let mut s = *cell;
            s.sort_unstable();
            if s.windows(2).any(|w| w[0] == w[1]) {
                r.push("G103", Severity::Error, ent(c as u32), format!("repeated vertex in {cell:?}"));
                return false;
            }
            true
        })
        .collect()
}

fn check_unused(r: &mut MeshReport, n: usize, cells: impl Iterator<Item = u32>) {
    let mut used = vec![false; n];
    for v in cells {
        if (v as usize) < n {
            used[v as usize] = true;
        }
    }
    for (i, u) in used.iter().enumerate() {
        if !u {
            r.push("G112", Severity::Info, Entity::Point(i as u32), "not used by any cell".into());
        }
    }
}

/// Relative tolerance below which a triangle area (vs. longest edge²) or tet volume (vs. longest edge³)
/// counts as zero.
pub const DEGENERATE_REL_TOL: f64 = 1e-12;

/// Validate a triangle surface (polylines and vertex cells are not checked).
pub fn validate_surface(s: &TriSurface) -> MeshReport {
    let mut r = MeshReport {
        kind: "surface",
        stats: MeshStats { points: s.points.len(), cells: s.triangles.len(), ..Default::default() },
        findings: Vec::new(),
    };
    check_points(&mut r, &s.points);
    if s.triangles.is_empty() {
        r.push("G113", Severity::Error, Entity::Mesh, "no triangles".into());
        return r.finish();
    }
    let ok = check_cells(&mut r, &s.triangles, s.points.len(), Entity::Triangle);
    check_unused(&mut r, s.points.len(), s.triangles.iter().flatten().copied());
    for (t, tri) in s.triangles.iter().enumerate() {
        if !ok[t] {
            continue;
        }
        let [a, b, c] = tri.map(|v| s.points[v as usize]);
        let l2 = (b - a).norm_squared().max((c - b).norm_squared()).max((a - c).norm_squared());
        let area2 = (b - a).cross(&(c - a)).norm();
        if area2 <= DEGENERATE_REL_TOL * l2 && area2.is_finite() {
            r.push("G104", Severity::Error, Entity::Triangle(t as u32), format!("zero area, vertices {tri:?}"));
        }
    }
    // Topology on the index-valid triangles only.
    let good: Vec<[u32; 3]> = s.triangles.iter().zip(&ok).filter(|(_, &o)| o).map(|(t, _)| *t).collect();
    let good_ids: Vec<u32> = (0..s.triangles.len() as u32).filter(|&t| ok[t as usize]).collect();
    let em = EdgeMap::new(&good);
    let mut boundary = 0;
    let mut nonman = 0;
    for e in 0..em.len() {
        let inc = em.triangles_of(e);
        let [a, b] = em.edges[e];
        match inc.len() {
            1 => {
                boundary += 1;
                r.push(
                    "G107",
                    Severity::Info,
                    Entity::Edge(a, b),
                    format!("only triangle {}", good_ids[inc[0] as usize]),
                );
            }
            2 => {
                let (t0, t1) = (&good[inc[0] as usize], &good[inc[1] as usize]);
                let dir = |t: &[u32; 3]| (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b);
                if dir(t0) == dir(t1) {
                    r.push(
                        "G109",
                        Severity::Warning,
                        Entity::Edge(a, b),
                        format!(
                            "triangles {} and {} traverse it in the same direction",
                            good_ids[inc[0] as usize], good_ids[inc[1] as usize]
                        ),
                    );
                }
            }
            _ => {
                nonman += 1;
                let ids: Vec<u32> = inc.iter().map(|&i| good_ids[i as usize]).collect();
                r.push("G106", Severity::Error, Entity::Edge(a, b), format!("{} triangles {:?}", inc.len(), ids));
            }
        }
    }
    let (comp, nc) = components_by_edges(&good);
    if nc > 1 {
        let mut sizes = vec![0usize; nc];
        for &c in &comp {
            sizes[c as usize] += 1;
        }
        for (c, n) in sizes.iter().enumerate() {
            r.push("G108", Severity::Info, Entity::Component(c as u32), format!("{n} triangles"));
        }
    }
    let sub = TriSurface { points: s.points.clone(), triangles: good, ..Default::default() };
    let vol = surface_signed_volume(&sub);
    if boundary == 0 && nonman == 0 && vol < 0.0 {
        r.push(
            "G110",
            Severity::Warning,
            Entity::Mesh,
            format!("closed surface has signed volume {vol:.6} < 0 (normals point inward)"),
        );
    }
    r.stats.boundary = boundary;
    r.stats.non_manifold = nonman;
    r.stats.components = nc;
    r.stats.signed_volume = vol;
    r.finish()
}

/// Validate a tet mesh: coordinates, indices, degenerate and inverted tets, faces shared by more than two tets,
/// boundary faces and face-connected components.
pub fn validate_tet_mesh(m: &TetMesh) -> MeshReport {
    let mut r = MeshReport {
        kind: "tet mesh",
        stats: MeshStats { points: m.points.len(), cells: m.tets.len(), ..Default::default() },
        findings: Vec::new(),
    };
    check_points(&mut r, &m.points);
    if m.tets.is_empty() {
        r.push("G113", Severity::Error, Entity::Mesh, "no tets".into());
        return r.finish();
    }
    let ok = check_cells(&mut r, &m.tets, m.points.len(), Entity::Tet);
    check_unused(&mut r, m.points.len(), m.tets.iter().flatten().copied());
    let mut total = 0.0;
    for (t, tet) in m.tets.iter().enumerate() {
        if !ok[t] {
            continue;
        }
        let p = tet.map(|v| m.points[v as usize]);
        let v = tet_signed_volume(&p);
        total += v;
        let mut lmax = 0.0f64;
        for i in 0..4 {
            for j in i + 1..4 {
                lmax = lmax.max((p[i] - p[j]).norm());
            }
        }
        if v.abs() <= DEGENERATE_REL_TOL * lmax.powi(3) {
            r.push("G105", Severity::Error, Entity::Tet(t as u32), format!("zero volume, vertices {tet:?}"));
        } else if v < 0.0 {
            r.push("G111", Severity::Error, Entity::Tet(t as u32), format!("signed volume {v:.6e} < 0"));
        }
    }
    // Faces: sorted keys; count tets per face.
    let mut faces: Vec<([u32; 3], u32)> = Vec::new();
    for (t, tet) in m.tets.iter().enumerate() {
        if !ok[t] {
            continue;
        }
        for skip in 0..4 {
            let mut k = [0u32; 3];
            let mut n = 0;
            for (i, &v) in tet.iter().enumerate() {
                if i != skip {
                    k[n] = v;
                    n += 1;
                }
            }
            k.sort_unstable();
            faces.push((k, t as u32));
        }
    }
    faces.sort_unstable();
    let mut uf = crate::topology::UnionFind::new(m.tets.len());
    let (mut boundary, mut nonman) = (0, 0);
    let mut i = 0;
    while i < faces.len() {
        let mut j = i + 1;
        while j < faces.len() && faces[j].0 == faces[i].0 {
            uf.union(faces[i].1, faces[j].1);
            j += 1;
        }
        match j - i {
            1 => boundary += 1,
            2 => {}
            n => {
                nonman += 1;
                let f = faces[i].0;
                r.push("G106", Severity::Error, Entity::Tet(faces[i].1), format!("face {f:?} shared by {n} tets"));
            }
        }
        i = j;
    }
    let (labels, nl) = uf.labels();
    // Sizes per label over index-valid tets (invalid ones are singletons and are not counted).
    let mut sizes = vec![0usize; nl];
    for (&l, &o) in labels.iter().zip(&ok) {
        if o {
            sizes[l as usize] += 1;
        }
    }
    let sizes: Vec<usize> = sizes.into_iter().filter(|&n| n > 0).collect();
    if sizes.len() > 1 {
        for (n, size) in sizes.iter().enumerate() {
            r.push("G108", Severity::Info, Entity::Component(n as u32), format!("{size} tets"));
        }
    }
    r.stats.boundary = boundary;
    r.stats.non_manifold = nonman;
    r.stats.components = sizes.len();
    r.stats.signed_volume = total;
    r.finish()
}
