//! The AVS UCD `.inp` of the labelled mesh (HiFlow3 formats doc §4, IncMV dialect as the evolved producer wrote
//! it): header, nodes, boundary triangles with materials 17/18/20 first, then tets with material 10; `cellId` is
//! the running index, restarting at 0 for the tets; node ids 0-based; coordinates with 12 significant digits.

use std::fmt::Write;

use msml_geom::P3;

use crate::analytics::format_g;
use crate::classify::MAT_TET;

/// Render the `.inp` text.
pub fn labelled_mesh_inp(points: &[P3], facets: &[[u32; 3]], facet_materials: &[i64], tets: &[[u32; 4]]) -> String {
    let mut s = String::with_capacity(points.len() * 48 + (facets.len() + tets.len()) * 32);
    let _ = writeln!(s, "{} {} 0 0 0", points.len(), facets.len() + tets.len());
    for (i, p) in points.iter().enumerate() {
        let _ = writeln!(s, "{i} {} {} {}", format_g(p.x, 12), format_g(p.y, 12), format_g(p.z, 12));
    }
    for (i, (f, m)) in facets.iter().zip(facet_materials).enumerate() {
        let _ = writeln!(s, "{i} {m} tri {} {} {}", f[0], f[1], f[2]);
    }
    for (i, t) in tets.iter().enumerate() {
        let _ = writeln!(s, "{i} {MAT_TET} tet {} {} {} {}", t[0], t[1], t[2], t[3]);
    }
    s
}

/// A UCD `.inp` read back: nodes (ids mapped to 0-based positions), triangles with material, tets.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InpMesh {
    /// Node coordinates in file order.
    pub points: Vec<P3>,
    /// Triangles (positions into `points`) and their material.
    pub triangles: Vec<([u32; 3], i64)>,
    /// Tets (positions into `points`).
    pub tets: Vec<[u32; 4]>,
}

/// Parse a UCD `.inp` with `tri` and `tet` cells (other cell types are skipped). Errors name the line.
pub fn parse_inp(text: &str) -> Result<InpMesh, String> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim_start().starts_with('#') && !l.trim().is_empty());
    let (hl, header) = lines.next().ok_or("empty file")?;
    let h: Vec<usize> = header
        .split_whitespace()
        .map(|x| x.parse().map_err(|_| format!("line {}: bad header", hl + 1)))
        .collect::<Result<_, _>>()?;
    if h.len() < 2 {
        return Err(format!("line {}: header needs node and cell counts", hl + 1));
    }
    let (nn, nc) = (h[0], h[1]);
    let mut m = InpMesh::default();
    let mut ids: Vec<(i64, u32)> = Vec::with_capacity(nn);
    for k in 0..nn {
        let (ln, l) = lines.next().ok_or(format!("expected {nn} nodes, file ends after {k}"))?;
        let f: Vec<&str> = l.split_whitespace().collect();
        let bad = || format!("line {}: bad node record", ln + 1);
        if f.len() < 4 {
            return Err(bad());
        }
        let id: i64 = f[0].parse().map_err(|_| bad())?;
        let c: Vec<f64> = f[1..4].iter().map(|x| x.parse().map_err(|_| bad())).collect::<Result<_, _>>()?;
        ids.push((id, k as u32));
        m.points.push(P3::new(c[0], c[1], c[2]));
    }
    ids.sort_unstable();
    let map = |id: i64, ln: usize| -> Result<u32, String> {
        ids.binary_search_by_key(&id, |x| x.0)
            .map(|i| ids[i].1)
            .map_err(|_| format!("line {}: unknown node id {id}", ln + 1))
    };
    for k in 0..nc {
        let (ln, l) = lines.next().ok_or(format!("expected {nc} cells, file ends after {k}"))?;
        let f: Vec<&str> = l.split_whitespace().collect();
        let bad = || format!("line {}: bad cell record", ln + 1);
        if f.len() < 3 {
            return Err(bad());
        }
        let mat: i64 = f[1].parse().map_err(|_| bad())?;
        let nodes: Vec<i64> = f[3..].iter().map(|x| x.parse().map_err(|_| bad())).collect::<Result<_, _>>()?;
        match f[2] {
            "tri" if nodes.len() == 3 => {
                m.triangles.push(([map(nodes[0], ln)?, map(nodes[1], ln)?, map(nodes[2], ln)?], mat))
            }
            "tet" if nodes.len() == 4 => {
                m.tets.push([map(nodes[0], ln)?, map(nodes[1], ln)?, map(nodes[2], ln)?, map(nodes[3], ln)?])
            }
            "tri" | "tet" => return Err(bad()),
            _ => {}
        }
    }
    Ok(m)
}
