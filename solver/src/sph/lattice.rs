//! Particles on a square lattice in the plane, the way SPH cases start
//! their fluid and lay their walls: one particle at the centre of each
//! square cell of edge Δ, so that a block's particles fill it with mass
//! ρ0 Δ² each and blocks laid side by side continue one lattice.

/// Particles at the centres of `counts` square cells of edge `spacing`
/// from `origin`, row after row (2-D, z = 0).
pub fn cell_centres(origin: [f64; 2], counts: [usize; 2], spacing: f64) -> Vec<[f64; 3]> {
    (0..counts[1])
        .flat_map(|j| {
            (0..counts[0]).map(move |i| {
                [
                    origin[0] + (i as f64 + 0.5) * spacing,
                    origin[1] + (j as f64 + 0.5) * spacing,
                    0.0,
                ]
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Row after row from the origin, at the cells' centres: the first
    /// particle half a cell in from the corner, the second one cell to its
    /// right, the row's end one cell below the far edge.
    #[test]
    fn the_cells_are_filled_row_after_row_at_their_centres() {
        let x = cell_centres([1.0, -2.0], [3, 2], 0.5);
        assert_eq!(x.len(), 6);
        assert_eq!(x[0], [1.25, -1.75, 0.0]);
        assert_eq!(x[1], [1.75, -1.75, 0.0]);
        assert_eq!(x[3], [1.25, -1.25, 0.0]);
        assert_eq!(x[5], [2.25, -1.25, 0.0]);
    }
}
