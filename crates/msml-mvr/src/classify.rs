//! Upper/lower side (paper Algorithms 1 and 2) and anterior/posterior leaflet (Algorithm 3) of the boundary
//! facets of a volume mesh, against the annotated segmentation S′ (docs §5).

use msml_geom::query::{PointIndex, SurfaceLocator};
use msml_geom::{TriSurface, P3, V3};
use rayon::prelude::*;

use crate::error::MvrError;
use crate::landmarks::{self, AnnulusLandmarks, ANTERIOR, POSTERIOR};
use crate::mesh;

/// Material ID of the tetrahedra in the `.inp`.
pub const MAT_TET: i64 = 10;
/// Material ID of upper (atrial) anterior facets.
pub const MAT_UPPER_ANTERIOR: i64 = 17;
/// Material ID of upper (atrial) posterior facets.
pub const MAT_UPPER_POSTERIOR: i64 = 18;
/// Material ID of lower (ventricular) facets.
pub const MAT_LOWER: i64 = 20;

/// How the segmentation's triangle normals N′ are oriented.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NormalOrientation {
    /// Each leaflet component is flipped so that its area-weighted mean normal points to the atrium (default).
    Atrial,
    /// Keep the triangle winding as it is (the original's behaviour).
    Winding,
}

/// Which up/low algorithm to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SideAlgorithm {
    /// Algorithm 2: half spaces, one vote per facet vertex (default; used by the evolved original).
    HalfSpaces,
    /// Algorithm 1: compare the facet normal with N′ at the closest point of its first vertex (MSML 1.0).
    Normals,
}

impl SideAlgorithm {
    /// Parse the parameter spelling (`halfspaces`/`2`, `normals`/`1`).
    pub fn parse(s: &str) -> Result<Self, MvrError> {
        match s.to_ascii_lowercase().as_str() {
            "halfspaces" | "half-spaces" | "2" | "algorithm2" => Ok(SideAlgorithm::HalfSpaces),
            "normals" | "1" | "algorithm1" => Ok(SideAlgorithm::Normals),
            _ => Err(MvrError::Parameter {
                name: "sideAlgorithm".into(),
                message: format!("`{s}` is not `halfspaces` or `normals`"),
            }),
        }
    }
}

/// The annotated segmentation S′ prepared for queries.
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// Point coordinates.
    pub points: Vec<P3>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// `VertexIDs` per point.
    pub ids: Vec<i64>,
    /// Annulus landmarks 0–15.
    pub landmarks: AnnulusLandmarks,
    /// Unit atrial axis (LSQ normal of the landmarks, oriented by the clockwise convention).
    pub atrial_axis: V3,
    /// Oriented unit normal per triangle.
    pub normals: Vec<V3>,
    /// Edge-connected component of every triangle.
    pub component: Vec<u32>,
    /// Per component: area-weighted mean normal (before orientation) and whether it was flipped.
    pub component_orientation: Vec<(V3, bool)>,
    /// Triangles whose winding was reversed to make each component consistent.
    pub rewound: usize,
    locator: SurfaceLocator,
    leaflet_points: PointIndex,
}

impl Segmentation {
    /// Validate and prepare `s` (named `input` in errors).
    pub fn new(input: &str, s: &TriSurface, orientation: NormalOrientation) -> Result<Self, MvrError> {
        mesh::check_surface(input, s)?;
        let ids = landmarks::vertex_ids(input, s)?;
        for label in [ANTERIOR, POSTERIOR] {
            if !ids.contains(&label) {
                return Err(MvrError::MissingLeafletLabel { input: input.into(), label: label as u32 });
            }
        }
        let landmarks = landmarks::collect_landmarks(input, &s.points, &ids)?;
        let (_, axis) = landmarks::atrial_axis(&landmarks.points);
        // Consistent winding per edge-connected component first (VTK's normal filter with consistency on did
        // this in the original), then the explicit atrial orientation per component.
        let mut oriented =
            TriSurface { points: s.points.clone(), triangles: s.triangles.clone(), ..Default::default() };
        let report = msml_geom::query::orient_consistently(&mut oriented);
        let component = report.component.clone();
        let n_comp = report.num_components();
        let mut sums = vec![V3::zeros(); n_comp];
        for (t, &c) in oriented.triangles.iter().zip(&component) {
            sums[c as usize] += mesh::area_vector(&s.points, t);
        }
        let component_orientation: Vec<(V3, bool)> = sums
            .iter()
            .map(|m| {
                let mean = if m.norm() > 0.0 { m.normalize() } else { *m };
                (mean, orientation == NormalOrientation::Atrial && mean.dot(&axis) < 0.0)
            })
            .collect();
        let normals = oriented
            .triangles
            .iter()
            .zip(&component)
            .map(|(t, &c)| {
                let n = mesh::triangle_normal(&s.points, t);
                if component_orientation[c as usize].1 {
                    -n
                } else {
                    n
                }
            })
            .collect();
        let rewound = report.flipped.len();
        let labelled: Vec<u32> =
            (0..ids.len() as u32).filter(|&i| matches!(ids[i as usize], ANTERIOR | POSTERIOR)).collect();
        // On the triangles as given, not the rewound copy: a closest point's rounding depends on corner order.
        let locator = SurfaceLocator::new(s).map_err(|e| MvrError::from_query(input, &s.points, e))?;
        let leaflet_points =
            PointIndex::with_subset(&s.points, &labelled).map_err(|e| MvrError::from_query(input, &s.points, e))?;
        Ok(Segmentation {
            locator,
            leaflet_points,
            points: s.points.clone(),
            triangles: s.triangles.clone(),
            ids,
            landmarks,
            atrial_axis: axis,
            normals,
            component,
            component_orientation,
            rewound,
        })
    }

    /// Signed half-space test of Algorithm 2 for one vertex: +1 if `v` lies on the positive side of the plane
    /// through its closest point p′ with normal N′(c′), −1 otherwise (a zero counts as −1, as in the paper).
    pub fn half_space_vote(&self, v: &P3) -> i32 {
        let c = self.locator.closest_point(v);
        if self.normals[c.triangle as usize].dot(&(v - c.point)) > 0.0 {
            1
        } else {
            -1
        }
    }

    /// The leaflet label (17/18) of the labelled point of S′ nearest to `v`. This is exactly the first labelled
    /// point the original's growing k-nearest search meets, found directly, so it always terminates.
    pub fn nearest_leaflet_label(&self, v: &P3) -> i64 {
        let (i, _) = self.leaflet_points.nearest(v).expect("labels checked in new()");
        self.ids[i as usize]
    }

    /// Leaflet label (17/18) at the closest point of S′ to `v`: the majority of the 17/18 labels of the closest
    /// triangle's vertices, or the nearest labelled point if that triangle carries none. Unlike a nearest-point
    /// query this is unambiguous where the two unwelded leaflets have coincident points (the commissures).
    pub fn leaflet_at(&self, v: &P3) -> i64 {
        let c = self.locator.closest_point(v);
        let t = self.triangles[c.triangle as usize];
        let vote: i32 = t
            .iter()
            .map(|&i| match self.ids[i as usize] {
                ANTERIOR => 1,
                POSTERIOR => -1,
                _ => 0,
            })
            .sum();
        match vote.cmp(&0) {
            std::cmp::Ordering::Greater => ANTERIOR,
            std::cmp::Ordering::Less => POSTERIOR,
            std::cmp::Ordering::Equal => self.nearest_leaflet_label(v),
        }
    }

    /// `VertexIDs` of the S′ point nearest to `v` (any label).
    pub fn nearest_id(&self, v: &P3, tree: &PointIndex) -> i64 {
        let (i, _) = tree.nearest(v).expect("non-empty");
        self.ids[i as usize]
    }
}

/// Upper (true) or lower (false) side of every facet of S (`facets` index into `points`).
pub fn classify_sides(seg: &Segmentation, points: &[P3], facets: &[[u32; 3]], alg: SideAlgorithm) -> Vec<bool> {
    match alg {
        SideAlgorithm::HalfSpaces => {
            // One vote per vertex, computed once per vertex (a facet's indicator is the sum of its vertices' votes).
            let mut used: Vec<u32> = facets.iter().flatten().copied().collect();
            used.sort_unstable();
            used.dedup();
            let votes: Vec<i32> = used.par_iter().map(|&v| seg.half_space_vote(&points[v as usize])).collect();
            let mut vote_of = vec![0i32; points.len()];
            for (&v, &s) in used.iter().zip(&votes) {
                vote_of[v as usize] = s;
            }
            facets.iter().map(|f| f.iter().map(|&v| vote_of[v as usize]).sum::<i32>() > 0).collect()
        }
        SideAlgorithm::Normals => facets
            .par_iter()
            .map(|f| {
                let n = mesh::triangle_normal(points, f);
                let c = seg.locator.closest_point(&points[f[0] as usize]);
                n.dot(&seg.normals[c.triangle as usize]) > 0.0
            })
            .collect(),
    }
}

/// Anterior (true) or posterior (false) for each facet: one vote per vertex by the nearest labelled S′ point
/// (+1 for 17, −1 for 18); anterior iff the sum is positive (three votes never tie).
pub fn classify_leaflets(seg: &Segmentation, points: &[P3], facets: &[[u32; 3]]) -> Vec<bool> {
    facets
        .par_iter()
        .map(|f| {
            f.iter()
                .map(|&v| if seg.nearest_leaflet_label(&points[v as usize]) == ANTERIOR { 1 } else { -1 })
                .sum::<i32>()
                > 0
        })
        .collect()
}

/// Facet material IDs: lower 20, upper anterior 17, upper posterior 18.
pub fn facet_materials(seg: &Segmentation, points: &[P3], facets: &[[u32; 3]], alg: SideAlgorithm) -> Vec<i64> {
    let upper = classify_sides(seg, points, facets, alg);
    let upper_facets: Vec<[u32; 3]> = facets.iter().zip(&upper).filter(|(_, &u)| u).map(|(f, _)| *f).collect();
    let anterior = classify_leaflets(seg, points, &upper_facets);
    let mut a = anterior.into_iter();
    upper
        .iter()
        .map(|&u| {
            if !u {
                MAT_LOWER
            } else if a.next().unwrap_or(false) {
                MAT_UPPER_ANTERIOR
            } else {
                MAT_UPPER_POSTERIOR
            }
        })
        .collect()
}

/// Number of edge-connected components of the facet subset `sel` (used to check label sets in tests and reports).
pub fn edge_components(facets: &[[u32; 3]], sel: &[bool]) -> usize {
    component_sizes(facets, sel).len()
}

/// Facet counts of the edge-connected components of the facet subset `sel`, largest first.
pub fn component_sizes(facets: &[[u32; 3]], sel: &[bool]) -> Vec<usize> {
    let chosen: Vec<usize> = (0..facets.len()).filter(|&i| sel[i]).collect();
    if chosen.is_empty() {
        return Vec::new();
    }
    // (edge key, local facet index), sorted so shared edges are adjacent.
    let mut edges: Vec<((u32, u32), u32)> = Vec::with_capacity(chosen.len() * 3);
    for (li, &fi) in chosen.iter().enumerate() {
        let f = facets[fi];
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            edges.push(((a.min(b), a.max(b)), li as u32));
        }
    }
    edges.sort_unstable();
    let mut parent: Vec<u32> = (0..chosen.len() as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for w in edges.windows(2) {
        if w[0].0 == w[1].0 {
            let (a, b) = (find(&mut parent, w[0].1), find(&mut parent, w[1].1));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut size = vec![0usize; chosen.len()];
    for i in 0..chosen.len() as u32 {
        size[find(&mut parent, i) as usize] += 1;
    }
    let mut sizes: Vec<usize> = size.into_iter().filter(|&s| s > 0).collect();
    sizes.sort_unstable_by(|a, b| b.cmp(a));
    sizes
}
