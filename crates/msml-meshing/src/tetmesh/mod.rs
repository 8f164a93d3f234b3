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
//! 7. **Sliver removal**: peel boundary slivers (smallest dihedral below the threshold) while the boundary
//!    stays manifold; slivers that cannot be peeled are destroyed by moving one of their vertices — surface
//!    samples jump to another candidate on the input (so vertices always stay on the input surface), interior
//!    points jitter — and re-triangulating (a local search: a move is kept only where no problem remains near
//!    it). Every round also applies 2-3 / 3-2 flips inside the kept set, which change neither the boundary nor
//!    the volume. The round with the best quality (no non-manifold vertex, largest smallest dihedral) is kept.
//!
//! Every boundary vertex lies on the input surface, so the boundary is the input's piecewise-linear
//! interpolant at the sample spacing: the Hausdorff distance is the chord error (≤ `facetDistance` by the
//! curvature rule) plus the sampling of sharp rims.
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
//! * `facetAngle` — validated in (0°, 30°] (CGAL's termination bound) and reported against the boundary's
//!   smallest facet angle; Poisson-disk samples give well-shaped Delaunay facets without an explicit criterion.
//! * `cellSize` — interior lattice edge `1.5·cellSize` (circumradius of its tets ≈ 0.84·cellSize). Must be > 0.
//! * `cellRadiusEdgeRatio` — validated `≥ 2` (CGAL's termination guarantee for Delaunay refinement) and
//!   reported; the construction (well-spaced points) keeps the ratio low without refinement.
//! * `preserveFeatures`, `odt`, `lloyd`, `pertube`, `exude` — accepted for compatibility; sliver removal is
//!   always on, global optimisers are not implemented (see [`MeshingParams`]).

pub mod complex;
pub mod delaunay;
pub mod mesher;
pub mod operator;
pub mod predicates;
pub mod quality;
pub mod relocate;
pub mod sampling;
pub mod surface;

pub use mesher::{boundary_faces, components, mesh_volume, MeshQualityReport, MeshingError, MeshingParams};
