//! Catmull-Clark subdivision of polygon meshes, and the stencil table it reduces to.
//!
//! The topology never changes while tracking, so L levels of subdivision are one fixed sparse linear
//! map from cage vertices to refined vertices. [`refine`] runs a general Catmull-Clark (any polygon
//! sizes; boundaries by the usual crease rules) on weight vectors instead of positions, which yields
//! that map directly: each refined vertex is a fixed weighted sum of cage vertices.

use std::collections::HashMap;

/// A polygon mesh's topology: faces as vertex index lists, counter-clockwise seen from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct PolyMesh {
    pub num_vertices: usize,
    pub faces: Vec<Vec<u32>>,
}

/// Refined vertices as weighted sums of cage vertices, in compressed-row form: the weights of
/// refined vertex `i` are `weights[offsets[i]..offsets[i+1]]` over cage vertices `indices[..]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Stencil {
    pub offsets: Vec<u32>,
    pub indices: Vec<u32>,
    pub weights: Vec<f32>,
}

impl Stencil {
    pub fn num_rows(&self) -> usize {
        self.offsets.len() - 1
    }
    /// The row of refined vertex `i`.
    #[inline]
    pub fn row(&self, i: usize) -> impl Iterator<Item = (u32, f32)> + '_ {
        let (a, b) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
        self.indices[a..b].iter().copied().zip(self.weights[a..b].iter().copied())
    }
}

/// The result of refining a cage: the refined mesh's faces and the stencil that places its vertices.
#[derive(Debug, Clone)]
pub struct Refined {
    pub mesh: PolyMesh,
    pub stencil: Stencil,
}

type Row = Vec<(u32, f64)>;

/// Sparse rows, summed: `sum of w_k * rows[k]`.
fn combine(terms: &[(f64, &Row)]) -> Row {
    let mut acc: HashMap<u32, f64> = HashMap::new();
    for (w, row) in terms {
        for &(i, x) in row.iter() {
            *acc.entry(i).or_insert(0.0) += w * x;
        }
    }
    let mut r: Row = acc.into_iter().filter(|(_, x)| x.abs() > 1e-12).collect();
    r.sort_unstable_by_key(|&(i, _)| i);
    r
}

/// An error in the cage's topology (Catmull-Clark needs a manifold mesh).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TopologyError {
    #[error("edge {0}-{1} is shared by more than two faces")]
    NonManifoldEdge(u32, u32),
    #[error("face {0} has fewer than 3 vertices or an index out of range")]
    BadFace(usize),
}

/// One level of Catmull-Clark on meshes whose vertices are sparse weight rows over the cage.
/// New vertices are ordered: vertex points, then face points, then edge points.
fn cc_level(mesh: &PolyMesh, rows: &[Row]) -> Result<(PolyMesh, Vec<Row>), TopologyError> {
    let nv = mesh.num_vertices;
    let nf = mesh.faces.len();
    // Edge table: (lo, hi) -> (index, adjacent faces).
    let mut edges: HashMap<(u32, u32), (usize, Vec<usize>)> = HashMap::new();
    let mut edge_list: Vec<(u32, u32)> = Vec::new();
    for (fi, f) in mesh.faces.iter().enumerate() {
        if f.len() < 3 || f.iter().any(|&v| v as usize >= nv) {
            return Err(TopologyError::BadFace(fi));
        }
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            let key = (a.min(b), a.max(b));
            let n = edge_list.len();
            let e = edges.entry(key).or_insert_with(|| (n, Vec::new()));
            if e.0 == n {
                edge_list.push(key);
            }
            e.1.push(fi);
            if e.1.len() > 2 {
                return Err(TopologyError::NonManifoldEdge(key.0, key.1));
            }
        }
    }
    let face_rows: Vec<Row> = mesh
        .faces
        .iter()
        .map(|f| {
            let w = 1.0 / f.len() as f64;
            combine(&f.iter().map(|&v| (w, &rows[v as usize])).collect::<Vec<_>>())
        })
        .collect();
    let edge_rows: Vec<Row> = edge_list
        .iter()
        .map(|&(a, b)| {
            let adj = &edges[&(a, b)].1;
            let (ra, rb) = (&rows[a as usize], &rows[b as usize]);
            if adj.len() == 2 {
                combine(&[(0.25, ra), (0.25, rb), (0.25, &face_rows[adj[0]]), (0.25, &face_rows[adj[1]])])
            } else {
                combine(&[(0.5, ra), (0.5, rb)])
            }
        })
        .collect();
    // Per vertex: incident faces and edges.
    let mut v_faces: Vec<Vec<usize>> = vec![Vec::new(); nv];
    for (fi, f) in mesh.faces.iter().enumerate() {
        for &v in f {
            v_faces[v as usize].push(fi);
        }
    }
    let mut v_edges: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nv];
    for &(a, b) in &edge_list {
        v_edges[a as usize].push((a, b));
        v_edges[b as usize].push((a, b));
    }
    let vertex_rows: Vec<Row> = (0..nv)
        .map(|v| {
            let p = &rows[v];
            let boundary: Vec<u32> =
                v_edges[v].iter().filter(|k| edges[k].1.len() == 1).map(|&(a, b)| if a as usize == v { b } else { a }).collect();
            if v_edges[v].is_empty() {
                p.clone()
            } else if !boundary.is_empty() {
                // Crease rule along the boundary (corners with more than two boundary edges stay put).
                if boundary.len() == 2 {
                    combine(&[(0.75, p), (0.125, &rows[boundary[0] as usize]), (0.125, &rows[boundary[1] as usize])])
                } else {
                    p.clone()
                }
            } else {
                let n = v_edges[v].len() as f64;
                let mut terms: Vec<(f64, &Row)> = Vec::new();
                // (Q + 2R + (n - 3) P) / n with Q the mean face point and R the mean edge midpoint.
                let nfv = v_faces[v].len() as f64;
                for &fi in &v_faces[v] {
                    terms.push((1.0 / (nfv * n), &face_rows[fi]));
                }
                for &(a, b) in &v_edges[v] {
                    let other = if a as usize == v { b } else { a };
                    // 2R/n = (2/n) * mean of (P + other)/2 = sum of (P + other) / n^2.
                    terms.push((1.0 / (n * n), p));
                    terms.push((1.0 / (n * n), &rows[other as usize]));
                }
                terms.push(((n - 3.0) / n, p));
                combine(&terms)
            }
        })
        .collect();
    let fp = |fi: usize| (nv + fi) as u32;
    let ep = |a: u32, b: u32| (nv + nf + edges[&(a.min(b), a.max(b))].0) as u32;
    let mut faces = Vec::with_capacity(mesh.faces.iter().map(Vec::len).sum());
    for (fi, f) in mesh.faces.iter().enumerate() {
        let k = f.len();
        for i in 0..k {
            let (prev, cur, next) = (f[(i + k - 1) % k], f[i], f[(i + 1) % k]);
            faces.push(vec![cur, ep(cur, next), fp(fi), ep(prev, cur)]);
        }
    }
    let mut new_rows = vertex_rows;
    new_rows.extend(face_rows);
    new_rows.extend(edge_rows);
    Ok((PolyMesh { num_vertices: new_rows.len(), faces }, new_rows))
}

/// Refines `cage` by `levels` levels of Catmull-Clark and returns the refined faces with the stencil
/// table from cage vertices to refined vertices. Level 0 is the cage itself.
pub fn refine(cage: &PolyMesh, levels: u32) -> Result<Refined, TopologyError> {
    let mut mesh = cage.clone();
    let mut rows: Vec<Row> = (0..cage.num_vertices as u32).map(|i| vec![(i, 1.0)]).collect();
    for _ in 0..levels {
        let (m, r) = cc_level(&mesh, &rows)?;
        mesh = m;
        rows = r;
    }
    let mut stencil = Stencil { offsets: vec![0], indices: Vec::new(), weights: Vec::new() };
    for r in &rows {
        for &(i, w) in r {
            stencil.indices.push(i);
            stencil.weights.push(w as f32);
        }
        stencil.offsets.push(stencil.indices.len() as u32);
    }
    Ok(Refined { mesh, stencil })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    pub(crate) fn cube() -> (PolyMesh, Vec<Vec3>) {
        let p: Vec<Vec3> = (0..8)
            .map(|i| {
                Vec3::new(if i & 1 != 0 { 1.0 } else { -1.0 }, if i & 2 != 0 { 1.0 } else { -1.0 }, if i & 4 != 0 { 1.0 } else { -1.0 })
            })
            .collect();
        // Counter-clockwise seen from outside.
        let faces = vec![vec![0, 2, 3, 1], vec![4, 5, 7, 6], vec![0, 1, 5, 4], vec![2, 6, 7, 3], vec![0, 4, 6, 2], vec![1, 3, 7, 5]];
        (PolyMesh { num_vertices: 8, faces }, p)
    }

    fn apply(s: &Stencil, cage: &[Vec3]) -> Vec<Vec3> {
        (0..s.num_rows()).map(|i| s.row(i).map(|(j, w)| cage[j as usize] * w).sum()).collect()
    }

    fn edge_count(m: &PolyMesh) -> usize {
        let mut e = std::collections::HashSet::new();
        for f in &m.faces {
            for k in 0..f.len() {
                let (a, b) = (f[k], f[(k + 1) % f.len()]);
                e.insert((a.min(b), a.max(b)));
            }
        }
        e.len()
    }

    /// Largest angle between the normals of two faces sharing an edge.
    fn max_dihedral(m: &PolyMesh, p: &[Vec3]) -> f32 {
        let normal = |f: &Vec<u32>| {
            let c: Vec<Vec3> = f.iter().map(|&v| p[v as usize]).collect();
            (c[2] - c[0]).cross(c[3] - c[1]).normalize()
        };
        let mut by_edge: HashMap<(u32, u32), Vec<Vec3>> = HashMap::new();
        for f in &m.faces {
            let n = normal(f);
            for k in 0..f.len() {
                let (a, b) = (f[k], f[(k + 1) % f.len()]);
                by_edge.entry((a.min(b), a.max(b))).or_default().push(n);
            }
        }
        by_edge.values().map(|n| n[0].dot(n[1]).clamp(-1.0, 1.0).acos()).fold(0.0, f32::max)
    }

    #[test]
    fn cube_counts_follow_euler() {
        let (cube, _) = cube();
        for (level, v, f) in [(1, 26, 24), (2, 98, 96), (3, 386, 384)] {
            let r = refine(&cube, level).unwrap();
            assert_eq!(r.mesh.num_vertices, v);
            assert_eq!(r.mesh.faces.len(), f);
            // Closed genus-0 surface: V - E + F = 2.
            assert_eq!(v as i64 - edge_count(&r.mesh) as i64 + f as i64, 2);
        }
    }

    #[test]
    fn cube_first_level_by_hand() {
        let (cube, p) = cube();
        let r = refine(&cube, 1).unwrap();
        let q = apply(&r.stencil, &p);
        // Corner (1,1,1): (Q + 2R) / 3 with Q = (1/3,1/3,1/3), R = (2/3,2/3,2/3) -> 5/9.
        assert!((q[7] - Vec3::splat(5.0 / 9.0)).length() < 1e-6, "{:?}", q[7]);
        // Face point of +X face, edge point of the edge (1,1,1)-(1,1,-1): ((1,1,1)+(1,1,-1)+(1,0,0)+(0,1,0))/4.
        assert!((q[8 + 5] - Vec3::X).length() < 1e-6);
        assert!(q.iter().any(|x| (*x - Vec3::new(0.75, 0.75, 0.0)).length() < 1e-6));
    }

    #[test]
    fn stencil_rows_are_affine_and_surface_smooths() {
        let (cube, p) = cube();
        let mut last = std::f32::consts::PI;
        for level in 1..=4 {
            let r = refine(&cube, level).unwrap();
            for i in 0..r.stencil.num_rows() {
                let s: f32 = r.stencil.row(i).map(|(_, w)| w).sum();
                assert!((s - 1.0).abs() < 1e-5);
            }
            let q = apply(&r.stencil, &p);
            let d = max_dihedral(&r.mesh, &q);
            assert!(d < last * 0.7, "level {level}: {d} vs {last}");
            last = d;
            // The refined cube stays inside the cage and well outside the origin.
            assert!(q.iter().all(|x| x.abs().max_element() <= 1.0 + 1e-6 && x.length() > 0.5));
        }
        assert!(last < 0.15, "{last}");
    }

    #[test]
    fn general_polygons_and_boundaries() {
        // A closed triangular prism: two triangles and three quads.
        let prism =
            PolyMesh { num_vertices: 6, faces: vec![vec![0, 2, 1], vec![3, 4, 5], vec![0, 1, 4, 3], vec![1, 2, 5, 4], vec![2, 0, 3, 5]] };
        let r = refine(&prism, 1).unwrap();
        assert_eq!(r.mesh.faces.len(), 2 * 3 + 3 * 4);
        assert_eq!(r.mesh.num_vertices, 6 + 5 + 9);
        // An open square of one quad: boundary rules keep the corners' crease averages.
        let quad = PolyMesh { num_vertices: 4, faces: vec![vec![0, 1, 2, 3]] };
        let r = refine(&quad, 1).unwrap();
        assert_eq!(r.mesh.num_vertices, 9);
        let bad = PolyMesh { num_vertices: 4, faces: vec![vec![0, 1, 2], vec![0, 1, 3], vec![1, 0, 2, 3]] };
        assert!(refine(&bad, 1).is_err());
    }
}
