//! Tetrahedral volume meshing of closed surfaces: `CGALMeshVolumeFromSurface` (original name, ports and
//! parameters) and the generic `SurfaceToVolumeMesh`, both backed by [`mesh_volume`].
//!
//! # Method: restricted Delaunay of a sheet-aware surface sample
//! The target input is a marching-cubes shell of a mitral leaflet only ≈ 0.5 mm thick. Lattice methods
//! (isosurface stuffing) need a lattice spacing well below the thickness everywhere — the whole shell is
//! "boundary", so octree adaptivity cannot coarsen anything — which costs millions of tets. CGAL's Mesh_3 on the
//! same data produced a shell one tet thick with every vertex on the boundary. We reproduce that structure:
//!
//! 1. **Validate** the input: closed, edge- and vertex-manifold, consistently oriented outward, no degenerate
//!    or self-intersecting triangles (exact predicates; a grid finds candidate pairs in linear time).
//! 2. **Sample the surface**: a maximal Poisson-disk subset of points that lie *exactly* on the input
//!    ([`sampling`]). Spacing `≈ facetSize`, shrunk where curvature would make the chord error exceed
//!    `facetDistance`. Samples exclude each other only when their normals agree, so both sheets of a thin shell
//!    keep their samples (the shell is never perforated by under-sampling one side).
//! 3. **Interior Steiner points** on a body-centred cubic lattice of edge `≈ 1.5·cellSize`, only where the
//!    surface is farther than a clearance away (none inside a thin shell, as in CGAL's output).
//! 4. **Delaunay tetrahedralisation** ([`delaunay`], Bowyer–Watson, BRIO/Morton order, Shewchuk's exact
//!    predicates through the pure-Rust `robust` crate).
//! 5. **Restriction**: keep the tets whose centroid is inside the input (exact winding number along a
//!    vertical ray with symbolic perturbation, [`surface::InsideOracle`]).
//! 6. **Manifold repair**: at every vertex whose boundary link is not one cycle, add or remove the most
//!    ambiguous adjacent tet (centroid closest to the input) while that reduces the number of bad vertices.
//! 7. **Manifold search**: slivers aside, a restricted Delaunay of a noisy shell can pinch at a few vertices.
//!    Those vertices are moved — surface samples jump to another candidate on the input, interior points
//!    jitter — and the point set is re-triangulated (a local search: a move is kept only where no non-manifold
//!    vertex remains near it), until the boundary is a closed 2-manifold (typically 4–20 rounds). Every
//!    attempt's boundary is also checked combinatorially (each directed edge once, its twin once).
//! 8. **Sliver removal** on the fixed boundary: 2-3 / 3-2 flips inside the kept set (the union, hence boundary
//!    and volume, is unchanged; a 3-2 flip requires the edge *segment* to pierce its ring, else the two new tets
//!    would overlap), then **vertex relocation** ([`relocate`]): each vertex of a remaining sliver moves by a
//!    derivative-free pattern search to where the worst dihedral angle of its star is largest, keeping every
//!    star tet positive; boundary vertices stay within `0.1·facetDistance` of the input. Flips and relocation
//!    alternate while they help. Before output the mesh is checked for folds (a face shared by two tets on the
//!    same side of it) — an internal error, never written.
//!
//! Every boundary vertex lies on the input surface (or within `0.1·facetDistance` of it after relocation), so
//! the boundary is a piecewise-linear interpolant of the input at about the sample spacing: the Hausdorff
//! distance is the chord error (≤ `facetDistance` by the curvature rule for the sample positions; relocation may
//! slide vertices along the input and change it) plus the sampling of sharp rims plus the relocation offset. It is
//! measured both ways on every mesh and reported (and asserted in the tests).
//!
//! Determinism: every "random" choice is a hash of an index; parallel loops are order-preserving maps; no hash
//! map order reaches an output. The result is byte-identical for any thread count.
//!
//! # Licensing
//! Pure Rust. The only dependency added for the mesher is `robust` (Shewchuk's predicates, MIT OR Apache-2.0),
//! so the mesher keeps the workspace licence (MIT OR Apache-2.0); no copyleft backend (TetGen/`tritet`, CGAL) is
//! used or needed.
//!
//! # Parameters (CGAL names)
//! * `facetSize` — target surface sample spacing (CGAL: Delaunay-ball radius). Must be > 0.
//! * `facetDistance` — chord-error bound driving the curvature-adaptive spacing. Must be > 0.
//! * `facetAngle` — validated in (0°, 30°] (CGAL's termination bound), target of the facet-angle relocation
//!   (below) and reported against the boundary's smallest facet angle.
//! * `cellSize` — interior lattice edge `1.5·cellSize` (circumradius of its tets ≈ 0.84·cellSize). Must be > 0.
//! * `cellRadiusEdgeRatio` — validated `≥ 2` (CGAL's termination guarantee for Delaunay refinement) and
//!   reported; the construction (well-spaced points) keeps the ratio low without refinement.
//! * `preserveFeatures`, `odt`, `lloyd`, `pertube`, `exude` — accepted for compatibility; sliver removal
//!   (flips + relocation) is always on, global optimisers are not implemented (see [`MeshingParams`]).
//!
//! `facetAngle` drives a last, best-effort relocation of the vertices of boundary facets with a smaller angle
//! (same offset bound; no star's smallest dihedral angle may drop below the sliver threshold): on the P0067
//! marching-cubes shell it takes the facets below 20° from 5.7% to 3.3%. The rest are flat "cap" triangles whose
//! fix is a boundary edge flip, which on a nearly flat surface creates a flat tet — not done; the smallest facet
//! angle is reported. `cellRadiusEdgeRatio` is reported only.

pub mod complex;
pub mod delaunay;
pub mod mesher;
pub mod operator;
pub mod original;
pub mod predicates;
pub mod quality;
pub mod relocate;
pub mod sampling;
pub mod surface;

pub use mesher::{boundary_faces, components, mesh_volume, MeshQualityReport, MeshingError, MeshingParams};
