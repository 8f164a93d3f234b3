//! Symmetric sparse matrices in compressed-column form with both triangles stored (so a column is also
//! the row), plus the node-block pattern builder used by assembly.

use rayon::prelude::*;

/// Symmetric sparse matrix, full storage, sorted row indices in each column.
#[derive(Debug, Clone, PartialEq)]
pub struct SymCsc {
    /// Dimension.
    pub n: usize,
    /// Column pointers (`n + 1`).
    pub col_ptr: Vec<usize>,
    /// Row indices, sorted within each column.
    pub row_idx: Vec<usize>,
    /// Values.
    pub val: Vec<f64>,
}

/// Node-level sparsity pattern of a mesh with 3 dofs per node, and the dof-level matrix layout.
#[derive(Debug, Clone)]
pub struct BlockPattern {
    node_ptr: Vec<usize>,
    node_adj: Vec<usize>,
    /// Empty matrix (zeros) with the dof-level pattern.
    pub template: SymCsc,
}

impl BlockPattern {
    /// Pattern of all node pairs that share an element.
    pub fn from_elements<'a>(n_nodes: usize, elements: impl Iterator<Item = &'a [usize]>) -> Self {
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        for e in elements {
            for &j in e {
                for &i in e {
                    pairs.push((j, i));
                }
            }
        }
        pairs.par_sort_unstable();
        pairs.dedup();
        let mut node_ptr = vec![0usize; n_nodes + 1];
        for &(j, _) in &pairs {
            node_ptr[j + 1] += 1;
        }
        for j in 0..n_nodes {
            node_ptr[j + 1] += node_ptr[j];
        }
        let node_adj: Vec<usize> = pairs.iter().map(|p| p.1).collect();
        let n = 3 * n_nodes;
        let mut col_ptr = vec![0usize; n + 1];
        for j in 0..n_nodes {
            let deg = node_ptr[j + 1] - node_ptr[j];
            for c in 0..3 {
                col_ptr[3 * j + c + 1] = col_ptr[3 * j + c] + 3 * deg;
            }
        }
        let mut row_idx = Vec::with_capacity(col_ptr[n]);
        for j in 0..n_nodes {
            for _c in 0..3 {
                for &i in &node_adj[node_ptr[j]..node_ptr[j + 1]] {
                    row_idx.extend_from_slice(&[3 * i, 3 * i + 1, 3 * i + 2]);
                }
            }
        }
        let nnz = row_idx.len();
        BlockPattern { node_ptr, node_adj, template: SymCsc { n, col_ptr, row_idx, val: vec![0.0; nnz] } }
    }

    /// Position in `val` of entry (row dof `3·i + r`, column dof `3·j + c`); `i` must be adjacent to `j`.
    #[inline]
    pub fn position(&self, i: usize, r: usize, j: usize, c: usize) -> usize {
        let adj = &self.node_adj[self.node_ptr[j]..self.node_ptr[j + 1]];
        let p = adj.binary_search(&i).expect("node pair in pattern");
        self.template.col_ptr[3 * j + c] + 3 * p + r
    }

    /// Adds a dense element matrix (row-major, `(3·nen)²`, dof order node-major) into `val`.
    pub fn scatter(&self, val: &mut [f64], nodes: &[usize], ke: &[f64]) {
        let m = 3 * nodes.len();
        for (b, &j) in nodes.iter().enumerate() {
            for (a, &i) in nodes.iter().enumerate() {
                let adj = &self.node_adj[self.node_ptr[j]..self.node_ptr[j + 1]];
                let p = adj.binary_search(&i).expect("node pair in pattern");
                for c in 0..3 {
                    let base = self.template.col_ptr[3 * j + c] + 3 * p;
                    for r in 0..3 {
                        val[base + r] += ke[(3 * a + r) * m + 3 * b + c];
                    }
                }
            }
        }
    }
}

impl SymCsc {
    /// Number of stored entries (both triangles).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Diagonal matrix.
    pub fn diagonal(d: &[f64]) -> SymCsc {
        SymCsc { n: d.len(), col_ptr: (0..=d.len()).collect(), row_idx: (0..d.len()).collect(), val: d.to_vec() }
    }

    /// `y = A x` (parallel over rows; each row is summed in a fixed order, so the result is deterministic).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let f = |(i, yi): (usize, &mut f64)| {
            let mut s = 0.0;
            for k in self.col_ptr[i]..self.col_ptr[i + 1] {
                s += self.val[k] * x[self.row_idx[k]];
            }
            *yi = s;
        };
        if self.n > 20_000 {
            y.par_iter_mut().enumerate().with_min_len(4096).for_each(f);
        } else {
            y.iter_mut().enumerate().for_each(f);
        }
    }

    /// `y = A x + B z` for a matrix `B` with the same pattern (one pass over the pattern).
    pub fn mul_vec_pair(&self, x: &[f64], b: &SymCsc, z: &[f64], y: &mut [f64]) {
        debug_assert_eq!(self.row_idx.len(), b.row_idx.len());
        let f = |(i, yi): (usize, &mut f64)| {
            let mut s = 0.0;
            for k in self.col_ptr[i]..self.col_ptr[i + 1] {
                let r = self.row_idx[k];
                s += self.val[k] * x[r] + b.val[k] * z[r];
            }
            *yi = s;
        };
        if self.n > 20_000 {
            y.par_iter_mut().enumerate().with_min_len(4096).for_each(f);
        } else {
            y.iter_mut().enumerate().for_each(f);
        }
    }

    /// Entry (i, j) or 0.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let rows = &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]];
        match rows.binary_search(&i) {
            Ok(p) => self.val[self.col_ptr[j] + p],
            Err(_) => 0.0,
        }
    }

    /// Diagonal entries.
    pub fn diag(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.get(i, i)).collect()
    }

    /// Linear combination `Σ cᵢ Aᵢ` of matrices with the same pattern as `self`.
    pub fn combine(&self, terms: &[(f64, &SymCsc)]) -> SymCsc {
        let mut out = self.clone();
        out.val.par_iter_mut().enumerate().for_each(|(k, v)| {
            let mut s = 0.0;
            for (c, m) in terms {
                s += c * m.val[k];
            }
            *v = s;
        });
        out
    }

    /// Principal submatrix on the kept dofs: `map[i] = Some(new index)` (new indices increasing with i).
    pub fn principal_submatrix(&self, map: &[Option<usize>], n_new: usize) -> SymCsc {
        let mut col_ptr = Vec::with_capacity(n_new + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::with_capacity(self.nnz());
        let mut val = Vec::with_capacity(self.nnz());
        for j in 0..self.n {
            if map[j].is_none() {
                continue;
            }
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                if let Some(ni) = map[self.row_idx[k]] {
                    row_idx.push(ni);
                    val.push(self.val[k]);
                }
            }
            col_ptr.push(row_idx.len());
        }
        SymCsc { n: n_new, col_ptr, row_idx, val }
    }

    /// `self + E` where `E` is given as entries `(row, col, value)` (both triangles must be listed);
    /// duplicates are summed, new pattern entries are created.
    pub fn plus_entries(&self, entries: &[(usize, usize, f64)]) -> SymCsc {
        let mut e: Vec<(usize, usize, f64)> = entries.to_vec();
        // Sort by (col, row); stable so equal keys are summed in input order (determinism).
        e.sort_by(|a, b| (a.1, a.0).cmp(&(b.1, b.0)));
        let mut col_ptr = Vec::with_capacity(self.n + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::with_capacity(self.nnz() + e.len());
        let mut val = Vec::with_capacity(self.nnz() + e.len());
        let mut q = 0;
        for j in 0..self.n {
            let mut k = self.col_ptr[j];
            let kend = self.col_ptr[j + 1];
            while k < kend || (q < e.len() && e[q].1 == j) {
                let take_old = if q < e.len() && e[q].1 == j { k < kend && self.row_idx[k] <= e[q].0 } else { true };
                let (r, mut v) = if take_old {
                    let r = self.row_idx[k];
                    k += 1;
                    (r, self.val[k - 1])
                } else {
                    (e[q].0, 0.0)
                };
                while q < e.len() && e[q].1 == j && e[q].0 == r {
                    v += e[q].2;
                    q += 1;
                }
                row_idx.push(r);
                val.push(v);
            }
            col_ptr.push(row_idx.len());
        }
        SymCsc { n: self.n, col_ptr, row_idx, val }
    }
}

/// A [`SymCsc`] whose pattern consists of full 3×3 node blocks, stored block-wise (one index per block):
/// the product reads about half the bytes of the scalar layout, which matters because the PCG iteration
/// on the contact system is memory bound.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockSym3 {
    n_nodes: usize,
    /// Block column pointers (`n_nodes + 1`).
    block_ptr: Vec<usize>,
    /// Block row (node) index per block.
    block_row: Vec<u32>,
    /// 9 values per block: `val[9·b + 3·c + r] = A[3·I + r, 3·J + c]` for block b = (I, J).
    val: Vec<f64>,
}

impl BlockSym3 {
    /// Block copy of `a`, or `None` when its pattern is not made of full node blocks (e.g. after
    /// eliminating single components of a node).
    pub fn from_sym(a: &SymCsc) -> Option<BlockSym3> {
        if a.n % 3 != 0 || a.n / 3 > u32::MAX as usize {
            return None;
        }
        let n_nodes = a.n / 3;
        let mut block_ptr = Vec::with_capacity(n_nodes + 1);
        block_ptr.push(0);
        let mut block_row = Vec::with_capacity(a.nnz() / 9);
        let mut val = Vec::with_capacity(a.nnz());
        for j in 0..n_nodes {
            let cols = [3 * j, 3 * j + 1, 3 * j + 2];
            let rows0 = &a.row_idx[a.col_ptr[cols[0]]..a.col_ptr[cols[0] + 1]];
            if rows0.len() % 3 != 0 {
                return None;
            }
            for &c in &cols[1..] {
                if a.row_idx[a.col_ptr[c]..a.col_ptr[c + 1]] != *rows0 {
                    return None;
                }
            }
            for (q, t) in rows0.chunks_exact(3).enumerate() {
                if t[0] % 3 != 0 || t[1] != t[0] + 1 || t[2] != t[0] + 2 {
                    return None;
                }
                block_row.push((t[0] / 3) as u32);
                for &c in &cols {
                    let base = a.col_ptr[c] + 3 * q;
                    val.extend_from_slice(&a.val[base..base + 3]);
                }
            }
            block_ptr.push(block_row.len());
        }
        Some(BlockSym3 { n_nodes, block_ptr, block_row, val })
    }

    /// Dimension (dofs).
    pub fn dim(&self) -> usize {
        3 * self.n_nodes
    }

    /// `y = A x + B z` for a block matrix `B` with the same pattern (one pass over both).
    pub fn mul_vec_pair(&self, x: &[f64], b: &BlockSym3, z: &[f64], y: &mut [f64]) {
        debug_assert!(self.block_row == b.block_row && self.block_ptr == b.block_ptr);
        let f = |(j, yj): (usize, &mut [f64])| {
            let mut s = [0.0; 3];
            for k in self.block_ptr[j]..self.block_ptr[j + 1] {
                let i = 3 * self.block_row[k] as usize;
                let (va, vb) = (&self.val[9 * k..9 * k + 9], &b.val[9 * k..9 * k + 9]);
                let (xi, zi) = ([x[i], x[i + 1], x[i + 2]], [z[i], z[i + 1], z[i + 2]]);
                for c in 0..3 {
                    s[c] += va[3 * c] * xi[0] + va[3 * c + 1] * xi[1] + va[3 * c + 2] * xi[2];
                    s[c] += vb[3 * c] * zi[0] + vb[3 * c + 1] * zi[1] + vb[3 * c + 2] * zi[2];
                }
            }
            yj.copy_from_slice(&s);
        };
        if self.n_nodes > 7_000 {
            y.par_chunks_mut(3).enumerate().with_min_len(1024).for_each(f);
        } else {
            y.chunks_mut(3).enumerate().for_each(f);
        }
    }

    /// Whether `other` has the same block pattern (so [`BlockSym3::mul_vec_pair`] applies).
    pub fn same_pattern(&self, other: &BlockSym3) -> bool {
        self.block_ptr == other.block_ptr && self.block_row == other.block_row
    }

    /// `y = A x` (parallel over node rows, fixed summation order per row: deterministic).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let f = |(j, yj): (usize, &mut [f64])| {
            let mut s = [0.0; 3];
            for b in self.block_ptr[j]..self.block_ptr[j + 1] {
                let i = 3 * self.block_row[b] as usize;
                let v = &self.val[9 * b..9 * b + 9];
                let xi = [x[i], x[i + 1], x[i + 2]];
                for c in 0..3 {
                    s[c] += v[3 * c] * xi[0] + v[3 * c + 1] * xi[1] + v[3 * c + 2] * xi[2];
                }
            }
            yj.copy_from_slice(&s);
        };
        if self.n_nodes > 7_000 {
            y.par_chunks_mut(3).enumerate().with_min_len(1024).for_each(f);
        } else {
            y.chunks_mut(3).enumerate().for_each(f);
        }
    }
}
