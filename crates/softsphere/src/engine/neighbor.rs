//! Cell lists and a Verlet half neighbour list with a skin.
//!
//! Each pair appears once, under its lower index, with the periodic image of the partner it was found at. Positions are
//! wrapped into the box only when the list is rebuilt, so an image stays valid until the next rebuild.

use super::domain::{Domain, Image};
use super::vec3::Vec3;
#[cfg(test)]
use super::vec3::{dot, sub};
use crate::error::{ParamError, Result};

/// A uniform grid over the box; particles outside a non-periodic box fall into the edge cells.
#[derive(Debug, Clone)]
pub struct CellGrid {
    pub n: [usize; 3],
    pub size: Vec3,
    pub lower: Vec3,
}

impl CellGrid {
    pub fn new(domain: &Domain, cutoff: f64) -> Result<Self> {
        let mut n = [1usize; 3];
        let mut size = [0.0; 3];
        for a in 0..3 {
            let l = domain.length(a);
            if a < domain.dimension {
                if domain.periodic[a] && l < 2.0 * cutoff {
                    return Err(ParamError::new(
                        "box",
                        format!("length {l} along axis {a}"),
                        format!(">= 2 x the neighbour cutoff ({cutoff} m: largest diameter plus skin) on a periodic axis"),
                    ));
                }
                n[a] = ((l / cutoff).floor() as usize).clamp(1, 1 << 20);
            }
            size[a] = l / n[a] as f64;
        }
        if n.iter().product::<usize>() > 1 << 28 {
            return Err(ParamError::new("box", "too many cells", "fewer than 2^28 cells: use a larger skin or a smaller box"));
        }
        Ok(CellGrid { n, size, lower: domain.lower })
    }

    #[inline]
    fn coord(&self, x: f64, a: usize) -> i64 {
        ((x - self.lower[a]) / self.size[a]).floor() as i64
    }

    /// Cell index of a position (clamped into the grid).
    pub fn cell_of(&self, x: &Vec3) -> usize {
        let c = |a: usize| self.coord(x[a], a).clamp(0, self.n[a] as i64 - 1) as usize;
        c(0) + self.n[0] * (c(1) + self.n[1] * c(2))
    }

    pub fn count(&self) -> usize {
        self.n.iter().product()
    }
}

/// Particles binned by cell: `particles[start[c]..start[c + 1]]` lie in cell c.
pub struct Bins {
    pub start: Vec<u32>,
    pub particles: Vec<u32>,
}

/// Counting sort of particles by their (precomputed) cell.
pub fn bin_cells(grid: &CellGrid, cells: &[u32]) -> Bins {
    let mut start = vec![0u32; grid.count() + 1];
    for &c in cells {
        start[c as usize + 1] += 1;
    }
    for c in 0..grid.count() {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut particles = vec![0u32; cells.len()];
    for (i, &c) in cells.iter().enumerate() {
        particles[fill[c as usize] as usize] = i as u32;
        fill[c as usize] += 1;
    }
    Bins { start, particles }
}

/// Half neighbour list in compressed rows: partners of i are `partner[start[i]..start[i + 1]]`, all with index > i.
#[derive(Debug, Clone, Default)]
pub struct NeighborList {
    pub start: Vec<u32>,
    pub partner: Vec<u32>,
    pub image: Vec<Image>,
}

/// Cells (with the image each is seen at) that can hold partners of any point of cell `c`. Cells are at least the
/// cutoff wide, so that is the 3 x 3 x 3 block around it, except across a sheared boundary, where the block above or
/// below is displaced by the Lees-Edwards offset and spans up to four cells in x.
fn stencil(grid: &CellGrid, domain: &Domain, c: usize, cut: f64, out: &mut Vec<(usize, Image)>) {
    out.clear();
    let n = grid.n;
    let cc = [(c % n[0]) as i64, ((c / n[0]) % n[1]) as i64, (c / (n[0] * n[1])) as i64];
    // Neighbouring coordinates along an axis with their periodic image; non-periodic axes stop at the edge.
    let around = |a: usize, first: i64, last: i64, buf: &mut [(usize, i32); 6]| -> usize {
        let na = n[a] as i64;
        let mut m = 0;
        for k in first..=last {
            if domain.periodic[a] {
                // Wrap by comparison: ranges stay within one box either way (the shear offset is kept within half a
                // box), so no integer division.
                debug_assert!(k >= -na && k < 2 * na);
                let (c, image) = if k < 0 { (k + na, -1) } else if k >= na { (k - na, 1) } else { (k, 0) };
                buf[m] = (c as usize, image);
                m += 1;
            } else if k >= 0 && k < na {
                buf[m] = (k as usize, 0);
                m += 1;
            }
        }
        m
    };
    let (mut rz, mut ry, mut rx) = ([(0usize, 0i32); 6], [(0usize, 0i32); 6], [(0usize, 0i32); 6]);
    let nz = around(2, cc[2] - 1, cc[2] + 1, &mut rz);
    let ny = around(1, cc[1] - 1, cc[1] + 1, &mut ry);
    let le_offset = domain.lees_edwards.map(|le| le.offset);
    // Small periodic grids can reach one cell through two images: only then is a duplicate check needed.
    let small = (0..3).any(|a| domain.periodic[a] && n[a] < 4);
    for &(cz, kz) in &rz[..nz] {
        for &(cy, ky) in &ry[..ny] {
            let nx = match le_offset {
                Some(off) if ky != 0 => {
                    let lo = grid.lower[0] + cc[0] as f64 * grid.size[0] - ky as f64 * off;
                    let first = ((lo - cut - grid.lower[0]) / grid.size[0]).floor() as i64;
                    let last = ((lo + grid.size[0] + cut - grid.lower[0]) / grid.size[0]).floor() as i64;
                    around(0, first, last.min(first + 4), &mut rx)
                }
                _ => around(0, cc[0] - 1, cc[0] + 1, &mut rx),
            };
            for &(cx, kx) in &rx[..nx] {
                let entry = (cx + n[0] * (cy + n[1] * cz), Image::new([kx, ky, kz]));
                if !small || !out.contains(&entry) {
                    out.push(entry);
                }
            }
        }
    }
}

/// Builds the half list of pairs closer than r_i + r_j + skin. `exclude(i, j)` drops pairs (e.g. frozen-frozen).
/// Fastest when particles are sorted by cell (consecutive particles then share their cell's stencil). With
/// `threads > 1` the rows are built in parallel blocks and joined in order, so the list is the same.
pub fn build<F: Fn(usize, usize) -> bool + Sync>(
    domain: &Domain,
    grid: &CellGrid,
    positions: &[Vec3],
    radii: &[f64],
    skin: f64,
    exclude: F,
    threads: usize,
    cells: Option<&[u32]>,
) -> NeighborList {
    use rayon::prelude::*;
    // `cells`: each particle's cell when the caller has it already (the rebuild sorts by it).
    let computed;
    let cell_of_particle: &[u32] = match cells {
        Some(c) => c,
        None => {
            computed = positions.iter().map(|x| grid.cell_of(x) as u32).collect::<Vec<u32>>();
            &computed
        }
    };
    let bins = bin_cells(grid, cell_of_particle);
    let sorted = bins.particles.iter().enumerate().all(|(k, &j)| j as usize == k);
    let r_max = radii.iter().cloned().fold(0.0, f64::max);
    let n = positions.len();
    let rows = |lo: usize, hi: usize| -> (Vec<u32>, Vec<u32>, Vec<Image>) {
        let mut counts = Vec::with_capacity(hi - lo);
        let mut partner = Vec::with_capacity(8 * (hi - lo));
        let mut images = Vec::with_capacity(8 * (hi - lo));
        let mut cells: Vec<(usize, Image)> = Vec::with_capacity(32);
        // The stencil of the current cell as runs of particles: consecutive cells seen at the same image are one
        // index range when the particles are sorted by cell (a row of three cells along x, usually), and cells
        // numbered below the current one hold only lower indices, so they are left out. Same partners, same order
        // as cell by cell, with a third of the loop overhead.
        let mut runs: Vec<(usize, usize, usize, Image, Vec3)> = Vec::with_capacity(32);
        let mut current = usize::MAX;
        for i in lo..hi {
            let xi = positions[i];
            let c = cell_of_particle[i] as usize;
            if c != current {
                stencil(grid, domain, c, 2.0 * r_max + skin, &mut cells);
                runs.clear();
                for &(cell, image) in &cells {
                    if sorted && cell < c {
                        continue;
                    }
                    match runs.last_mut() {
                        Some(run) if sorted && run.3 == image && run.2 + 1 == cell => {
                            run.1 = bins.start[cell + 1] as usize;
                            run.2 = cell;
                        }
                        _ => runs.push((bins.start[cell] as usize, bins.start[cell + 1] as usize, cell, image, domain.image_shift(image).0)),
                    }
                }
                current = c;
            }
            let ri = radii[i];
            let before = partner.len();
            for &(first, last, _, image, shift) in &runs {
                let (xs, ys, zs) = (xi[0] - shift[0], xi[1] - shift[1], xi[2] - shift[2]);
                let mut check = |j: usize, xj: Vec3, rj: f64| {
                    let (dx, dy, dz) = (xj[0] - xs, xj[1] - ys, xj[2] - zs);
                    let reach = ri + rj + skin;
                    if dx * dx + dy * dy + dz * dz < reach * reach && !exclude(i, j) {
                        partner.push(j as u32);
                        images.push(image);
                    }
                };
                if sorted {
                    // Particles in cell order: the run's members are its index range; skip the part up to i.
                    let first = first.max(i + 1).min(last);
                    for ((j, &xj), &rj) in (first..).zip(&positions[first..last]).zip(&radii[first..last]) {
                        check(j, xj, rj);
                    }
                } else {
                    for &j in &bins.particles[first..last] {
                        let j = j as usize;
                        if j > i {
                            check(j, positions[j], radii[j]);
                        }
                    }
                }
            }
            counts.push((partner.len() - before) as u32);
        }
        (counts, partner, images)
    };
    let blocks = if threads > 1 && n > 4096 { 4 * threads } else { 1 };
    let bounds: Vec<(usize, usize)> = (0..blocks).map(|b| (n * b / blocks, n * (b + 1) / blocks)).collect();
    let parts: Vec<(Vec<u32>, Vec<u32>, Vec<Image>)> =
        if blocks > 1 { bounds.par_iter().map(|&(lo, hi)| rows(lo, hi)).collect() } else { vec![rows(0, n)] };
    let total: usize = parts.iter().map(|p| p.1.len()).sum();
    let mut list = NeighborList { start: Vec::with_capacity(n + 1), partner: Vec::with_capacity(total), image: Vec::with_capacity(total) };
    list.start.push(0);
    for (counts, partner, images) in parts {
        for c in counts {
            let last = *list.start.last().unwrap();
            list.start.push(last + c);
        }
        list.partner.extend(partner);
        list.image.extend(images);
    }
    list
}

/// Each particle's cell, and the order that sorts particles by cell (for cache locality of the force loop).
pub fn cell_order(grid: &CellGrid, positions: &[Vec3]) -> (Vec<u32>, Vec<u32>) {
    let cells: Vec<u32> = positions.iter().map(|x| grid.cell_of(x) as u32).collect();
    let order = bin_cells(grid, &cells).particles;
    (cells, order)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_pairs(domain: &Domain, x: &[Vec3], r: &[f64], skin: f64) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                for code in 0..27u8 {
                    let (shift, _) = domain.image_shift(Image(code));
                    let k = Image(code).k();
                    if (0..3).any(|a| k[a] != 0 && !domain.periodic[a]) {
                        continue;
                    }
                    let d = sub([x[j][0] + shift[0], x[j][1] + shift[1], x[j][2] + shift[2]], x[i]);
                    if dot(d, d) < (r[i] + r[j] + skin).powi(2) {
                        out.push((i, j));
                    }
                }
            }
        }
        out.sort();
        out
    }

    #[test]
    fn cell_list_finds_the_same_pairs_as_brute_force() {
        // a pseudo-random gas in a periodic box with one fixed axis, with and without Lees-Edwards shift
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for le in [None, Some(0.37)] {
            let mut domain = Domain::new(3, [0.0; 3], [4.0, 3.0, 5.0], [true, true, false]).unwrap();
            if let Some(off) = le {
                domain.set_lees_edwards(1.0).unwrap();
                domain.lees_edwards.as_mut().unwrap().offset = off;
            }
            let x: Vec<Vec3> = (0..300).map(|_| [4.0 * rnd(), 3.0 * rnd(), 5.0 * rnd()]).collect();
            let r: Vec<f64> = (0..300).map(|_| 0.1 + 0.1 * rnd()).collect();
            let grid = CellGrid::new(&domain, 2.0 * 0.2 + 0.05).unwrap();
            let list = build(&domain, &grid, &x, &r, 0.05, |_, _| false, 2, None);
            let mut got: Vec<(usize, usize)> = (0..x.len())
                .flat_map(|i| (list.start[i]..list.start[i + 1]).map(move |k| (i, k)))
                .map(|(i, k)| (i, list.partner[k as usize] as usize))
                .collect();
            got.sort();
            assert_eq!(got, brute_pairs(&domain, &x, &r, 0.05), "lees-edwards {le:?}");
        }
    }
}
