//! The momentum sweep of `operators` in the plane, four pairs at a time
//! in AVX2 vectors: a step spends most of its time here. It asks for AVX2
//! alone, which the x86-64 processors of the last decade have, AMD's Zen
//! among them (which lack AVX-512); on a processor without it the sweep
//! goes pair by pair.
//!
//! A place's partners are taken four by four: their bodies (eight
//! numbers each, `Body<2>`) come in two numbers at a time and are
//! gathered into one vector per field; the pair terms are
//! `Terms::momentum_pair`'s and `diffusion_pair`'s arithmetic, operation
//! for operation, so that every lane is the number the pair-by-pair sweep
//! gives. The place's own sums add in the four lanes, its partners' sums
//! pair by pair; the one to three partners left of a run wait for three
//! more, from the next places, and go four at a time with their owners in
//! the lanes too. The pair-by-pair sweep keeps this order
//! (`Sweep::momentum_chunk`), so the two give the same numbers bit for
//! bit (tested in `operators`). The loop is compiled once for each set of
//! terms a sweep can take, so that none does the arithmetic of a term it
//! leaves out.

use super::neighbours::Chunk;
use super::operators::{Body, ChunkSums, Fours, Leftovers, Sweep, whole_fours};

/// The momentum terms of chunk `c` into its `sums` (`Sweep::momentum`);
/// false, having done nothing, where the lanes do not apply: not in the
/// plane, or a processor without AVX2.
pub fn momentum<const D: usize>(
    sweep: &Sweep<'_, D>,
    c: &Chunk,
    sums: &mut ChunkSums<'_, D>,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if let Some(plane) = avx2::Plane::of(sweep) {
        assert_eq!(D, 2);
        // SAFETY: D = 2, so the types are the same.
        let sums = unsafe { &mut *(sums as *mut ChunkSums<'_, D>).cast::<ChunkSums<'_, 2>>() };
        // SAFETY: `Plane::of` found the features.
        unsafe { plane.momentum(c, sums) };
        return true;
    }
    let _ = (sweep, c, sums);
    false
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use crate::sph::operators::Terms;
    use std::arch::x86_64::*;

    /// A sweep in the plane on a processor with AVX2.
    pub struct Plane<'a> {
        sweep: Sweep<'a, 2>,
    }

    impl<'a> Plane<'a> {
        pub fn of<const D: usize>(sweep: &Sweep<'a, D>) -> Option<Self> {
            use std::arch::is_x86_feature_detected as has;
            if D != 2 || !has!("avx2") {
                return None;
            }
            // SAFETY: D = 2, so each pair of types is the same.
            let (bodies, mirrored, terms) = unsafe {
                (
                    &*(sweep.bodies as *const [Body<D>] as *const [Body<2>]),
                    &*(sweep.mirrored as *const [[f64; D]] as *const [[f64; 2]]),
                    &*(sweep.terms as *const Terms<D> as *const Terms<2>),
                )
            };
            let (places, fluid) = (sweep.list.order().len(), sweep.list.fluid());
            assert!(
                bodies.len() >= places && mirrored.len() >= places - fluid,
                "a sweep needs a body for each place and a mirrored velocity for each wall"
            );
            Some(Plane {
                sweep: Sweep {
                    bodies,
                    mirrored,
                    list: sweep.list,
                    terms,
                    lanes: false,
                },
            })
        }
    }

    /// Four bodies, one vector per field.
    struct Four {
        x: [__m256d; 2],
        v: [__m256d; 2],
        density: __m256d,
        inverse_density: __m256d,
        pressure_term: __m256d,
        mass: __m256d,
    }

    impl Four {
        /// One body on all four lanes. A loop makes it where it uses it:
        /// its broadcasts then read the body there and hold no registers
        /// across the loop.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn splat(b: &Body<2>) -> Four {
            let splat = _mm256_set1_pd;
            Four {
                x: [splat(b.position[0]), splat(b.position[1])],
                v: [splat(b.velocity[0]), splat(b.velocity[1])],
                density: splat(b.density),
                inverse_density: splat(b.inverse_density),
                pressure_term: splat(b.pressure_term),
                mass: splat(b.mass),
            }
        }
    }

    /// Field pair k (numbers 2k and 2k + 1 of each body) of bodies `j`,
    /// as one vector per field: [a0 a1 a2 a3] and [b0 b1 b2 b3]. Two
    /// 128-bit loads per vector and one unpack per field: no lane-crossing
    /// shuffle, which costs Zen eight operations.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn pair_of_fields(bodies: &[Body<2>], j: [usize; 4], k: usize) -> [__m256d; 2] {
        let at = |l: usize| -> *const f64 {
            debug_assert!(j[l] < bodies.len());
            // SAFETY: a place has a body (`Plane::momentum_with`), and
            // `Body<2>` is eight f64 in a row (`repr(C)`), k < 4.
            unsafe {
                let b: *const f64 = (bodies.get_unchecked(j[l]) as *const Body<2>).cast();
                b.add(2 * k)
            }
        };
        // SAFETY: two f64 from each of four bodies.
        let (even, odd) = unsafe {
            (
                _mm256_loadu2_m128d(at(2), at(0)),
                _mm256_loadu2_m128d(at(3), at(1)),
            )
        };
        [_mm256_unpacklo_pd(even, odd), _mm256_unpackhi_pd(even, odd)]
    }

    /// The bodies of places `j`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn load(bodies: &[Body<2>], j: [usize; 4]) -> Four {
        let [x0, x1] = pair_of_fields(bodies, j, 0);
        let [v0, v1] = pair_of_fields(bodies, j, 1);
        let [density, inverse_density] = pair_of_fields(bodies, j, 2);
        let [pressure_term, mass] = pair_of_fields(bodies, j, 3);
        Four {
            x: [x0, x1],
            v: [v0, v1],
            density,
            inverse_density,
            pressure_term,
            mass,
        }
    }

    /// The lanes of a vector.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn lanes(v: __m256d) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: four f64 into four f64.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), v) };
        out
    }

    /// Which terms a sweep takes, as the bits of the lanes' const
    /// parameter: each combination compiles to its own loop, without the
    /// arithmetic of the terms it leaves out (as `Terms::momentum_pair`
    /// leaves them out).
    const WRAP: u8 = 1;
    const LAMINAR: u8 = 2;
    const BULK: u8 = 4;
    const DIFFUSION: u8 = 8;

    impl Plane<'_> {
        /// x_i − x_j on four lanes, minimum image as `Image::separation`.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn separation<const TERMS: u8>(&self, i: &Four, j: &Four) -> [__m256d; 2] {
            let image = &self.sweep.terms.image;
            std::array::from_fn(|a| {
                let d = _mm256_sub_pd(i.x[a], j.x[a]);
                if TERMS & WRAP == 0 {
                    return d;
                }
                let length = _mm256_set1_pd(image.length[a]);
                let below = _mm256_cmp_pd(d, _mm256_set1_pd(-image.half[a]), _CMP_LT_OQ);
                let above = _mm256_cmp_pd(d, _mm256_set1_pd(image.half[a]), _CMP_GT_OQ);
                _mm256_sub_pd(
                    _mm256_add_pd(d, _mm256_and_pd(below, length)),
                    _mm256_and_pd(above, length),
                )
            })
        }

        /// `Terms::momentum_pair` on four partners whose laminar velocity
        /// is `viscous`: the forces and the kernel gradients, one vector
        /// per axis, and Morris's factors.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn momentum_four<const TERMS: u8>(
            &self,
            i: &Four,
            j: &Four,
            viscous: [__m256d; 2],
        ) -> ([__m256d; 2], [__m256d; 2], __m256d) {
            let t = self.sweep.terms;
            let splat = _mm256_set1_pd;
            let (mul, add, sub) = (_mm256_mul_pd, _mm256_add_pd, _mm256_sub_pd);
            let s = self.separation::<TERMS>(i, j);
            let r2 = add(mul(s[0], s[0]), mul(s[1], s[1]));
            let r = _mm256_sqrt_pd(r2);
            let sum = add(i.density, j.density);
            let soft = add(r2, splat(t.softening));
            let both = mul(soft, sum);
            let inverse = _mm256_div_pd(splat(1.0), mul(r2, both));
            let f = t.kernel.factors4(r, mul(mul(inverse, both), r));
            let inverse_both = mul(inverse, r2);
            let shrunk = mul(mul(f, r2), mul(inverse_both, sum));
            let mut scalar = _mm256_xor_pd(add(i.pressure_term, j.pressure_term), splat(-0.0));
            if TERMS & BULK != 0 {
                let dv = [sub(i.v[0], j.v[0]), sub(i.v[1], j.v[1])];
                let approach = add(mul(dv[0], s[0]), mul(dv[1], s[1]));
                let approach = _mm256_min_pd(approach, _mm256_setzero_pd());
                let bulk = mul(mul(splat(t.bulk), approach), inverse_both);
                scalar = add(scalar, bulk);
            }
            let pull = mul(scalar, f);
            let mut force = [mul(pull, s[0]), mul(pull, s[1])];
            if TERMS & LAMINAR != 0 {
                let laminar = mul(
                    mul(
                        mul(splat(2.0 * t.viscosity), i.inverse_density),
                        j.inverse_density,
                    ),
                    shrunk,
                );
                for (a, force) in force.iter_mut().enumerate() {
                    *force = add(*force, mul(laminar, sub(i.v[a], viscous[a])));
                }
            }
            (force, [mul(f, s[0]), mul(f, s[1])], shrunk)
        }

        /// `Sweep::momentum_chunk`, four partners at a time, in the loop
        /// compiled for the terms this sweep takes.
        #[target_feature(enable = "avx2")]
        pub fn momentum(&self, c: &Chunk, sums: &mut ChunkSums<'_, 2>) {
            let t = self.sweep.terms;
            let bit = |on: bool, bit: u8| if on { bit } else { 0 };
            let terms = bit(t.image.periodic, WRAP)
                | bit(t.viscosity != 0.0, LAMINAR)
                | bit(t.bulk != 0.0, BULK)
                | bit(t.diffusion != 0.0, DIFFUSION);
            macro_rules! dispatch {
                ($($bits:literal)*) => {
                    match terms {
                        $($bits => self.momentum_with::<$bits>(c, sums),)*
                        _ => unreachable!("four bits"),
                    }
                };
            }
            dispatch!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15)
        }

        /// `momentum` with the terms `TERMS`: each owner's fluid and then
        /// wall partners four at a time, its own sums in four lanes
        /// (`Fours`); the one to three left of each run four at a time
        /// once four have gathered (`Leftovers`), the chunk's last few
        /// pair by pair (`Sweep::momentum_chunk`, whose order this is).
        ///
        /// The indices into the bodies, the mirrored velocities, the
        /// chunk's accumulators and its gradients go unchecked: the list's
        /// partners are its places, for each of which `Plane::of` found a
        /// body and each wall place a mirrored velocity; the chunk's pairs
        /// reach no place past its end, to which its accumulators run; and
        /// its slots are the gradients' (`Sweep::momentum_share`). The
        /// checks were a tenth of the loop's instructions; debug builds
        /// keep them.
        #[target_feature(enable = "avx2")]
        fn momentum_with<const TERMS: u8>(&self, c: &Chunk, sums: &mut ChunkSums<'_, 2>) {
            let (list, bodies) = (self.sweep.list, self.sweep.bodies);
            let partners = list.partners();
            let mut left = [Leftovers::default(), Leftovers::default()];
            let (mul, add, splat) = (_mm256_mul_pd, _mm256_add_pd, _mm256_set1_pd);
            debug_assert_eq!(sums.acc.len(), c.end - sums.start);
            debug_assert_eq!(sums.rate.len(), c.end - sums.start);
            debug_assert_eq!(sums.gradients.len(), list.slots(c.owners.clone()).len());
            // SAFETY (all below): see the doc comment.
            let partner = |slot: usize| unsafe { *partners.get_unchecked(slot) } as usize;
            let gradient_at = |sums: &mut ChunkSums<'_, 2>, slot: usize| {
                let g = slot - sums.base;
                debug_assert!(g < sums.gradients.len());
                unsafe { sums.gradients.get_unchecked_mut(g) }.as_mut_ptr()
            };
            for i in c.owners.clone() {
                let bi = &bodies[i];
                let (fluid_slots, wall_slots) = (list.fluid_slots(i), list.wall_slots(i));
                let (fluid_fours, wall_fours) =
                    (whole_fours(&fluid_slots), whole_fours(&wall_slots));
                let mut own = [_mm256_setzero_pd(); 3];
                for slot in fluid_fours.clone().step_by(4) {
                    let j: [usize; 4] = std::array::from_fn(|l| partner(slot + l));
                    let four = load(bodies, j);
                    let mine = Four::splat(bi);
                    let (force, gradient, shrunk) =
                        self.momentum_four::<TERMS>(&mine, &four, four.v);
                    for a in 0..2 {
                        own[a] = add(own[a], mul(four.mass, force[a]));
                    }
                    let into_j = if TERMS & DIFFUSION != 0 {
                        let (into_i, into_j) = self.diffusion_four(&mine, &four, shrunk);
                        own[2] = add(own[2], into_i);
                        lanes(into_j)
                    } else {
                        [0.0; 4]
                    };
                    let pulls =
                        by_lane(mul(splat(bi.mass), force[0]), mul(splat(bi.mass), force[1]));
                    let gradients = by_lane(gradient[0], gradient[1]);
                    for l in 0..4 {
                        let k = j[l] - sums.start;
                        debug_assert!(k < sums.acc.len());
                        let into = unsafe { sums.acc.get_unchecked_mut(k) }.as_mut_ptr();
                        unsafe {
                            _mm_storeu_pd(into, _mm_sub_pd(_mm_loadu_pd(into), pulls[l]));
                            _mm_storeu_pd(gradient_at(sums, slot + l), gradients[l]);
                        }
                        if TERMS & DIFFUSION != 0 {
                            *unsafe { sums.rate.get_unchecked_mut(k) } += into_j[l];
                        }
                    }
                }
                for slot in wall_fours.clone().step_by(4) {
                    let j: [usize; 4] = std::array::from_fn(|l| partner(slot + l));
                    let four = load(bodies, j);
                    let viscous = self.mirrored(j);
                    let mine = Four::splat(bi);
                    let (force, gradient, _) = self.momentum_four::<TERMS>(&mine, &four, viscous);
                    for a in 0..2 {
                        own[a] = add(own[a], mul(four.mass, force[a]));
                    }
                    let gradients = by_lane(gradient[0], gradient[1]);
                    for (l, g) in gradients.into_iter().enumerate() {
                        unsafe { _mm_storeu_pd(gradient_at(sums, slot + l), g) };
                    }
                }
                let mut fours = Fours::<2>::default();
                let own = own.map(|v| lanes(v));
                for (l, four) in fours.0.iter_mut().enumerate() {
                    *four = ([own[0][l], own[1][l]], own[2][l]);
                }
                for slot in fluid_fours.end..fluid_slots.end {
                    if let Some(pairs) = left[0].push(i, slot) {
                        self.leftovers::<TERMS, true>(pairs, sums)
                    }
                }
                for slot in wall_fours.end..wall_slots.end {
                    if let Some(pairs) = left[1].push(i, slot) {
                        self.leftovers::<TERMS, false>(pairs, sums)
                    }
                }
                sums.close(i, fours.total());
            }
            for (left, fluid) in left.iter().zip([true, false]) {
                for &(i, slot) in left.rest() {
                    self.sweep.leftover_pair(i, slot, fluid, sums)
                }
            }
        }

        /// Four pairs (owner, slot) left over past their owners' whole
        /// fours, owners and all, each straight into the accumulators, as
        /// `Sweep::leftover_pair` takes them one by one.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn leftovers<const TERMS: u8, const FLUID: bool>(
            &self,
            pairs: [(usize, usize); 4],
            sums: &mut ChunkSums<'_, 2>,
        ) {
            let (list, bodies) = (self.sweep.list, self.sweep.bodies);
            let mul = _mm256_mul_pd;
            let i = pairs.map(|p| p.0);
            // SAFETY (all below): as in `momentum_with`.
            let j = pairs.map(|p| unsafe { *list.partners().get_unchecked(p.1) } as usize);
            let (mine, theirs) = (load(bodies, i), load(bodies, j));
            let viscous = if FLUID { theirs.v } else { self.mirrored(j) };
            let (force, gradient, shrunk) = self.momentum_four::<TERMS>(&mine, &theirs, viscous);
            let to_i = by_lane(mul(theirs.mass, force[0]), mul(theirs.mass, force[1]));
            let to_j = by_lane(mul(mine.mass, force[0]), mul(mine.mass, force[1]));
            let gradients = by_lane(gradient[0], gradient[1]);
            let diffusion = (FLUID && TERMS & DIFFUSION != 0).then(|| {
                let (into_i, into_j) = self.diffusion_four(&mine, &theirs, shrunk);
                (lanes(into_i), lanes(into_j))
            });
            for l in 0..4 {
                let ki = i[l] - sums.start;
                debug_assert!(ki < sums.acc.len());
                unsafe {
                    let into = sums.acc.get_unchecked_mut(ki).as_mut_ptr();
                    _mm_storeu_pd(into, _mm_add_pd(_mm_loadu_pd(into), to_i[l]));
                    if FLUID {
                        let kj = j[l] - sums.start;
                        debug_assert!(kj < sums.acc.len());
                        let into = sums.acc.get_unchecked_mut(kj).as_mut_ptr();
                        _mm_storeu_pd(into, _mm_sub_pd(_mm_loadu_pd(into), to_j[l]));
                        if let Some((into_i, into_j)) = diffusion {
                            *sums.rate.get_unchecked_mut(ki) += into_i[l];
                            *sums.rate.get_unchecked_mut(kj) += into_j[l];
                        }
                    }
                    let g = pairs[l].1 - sums.base;
                    debug_assert!(g < sums.gradients.len());
                    _mm_storeu_pd(
                        sums.gradients.get_unchecked_mut(g).as_mut_ptr(),
                        gradients[l],
                    );
                }
            }
        }

        /// `Terms::diffusion_pair` on four fluid pairs with Morris's
        /// factors `shrunk`, times the masses: what i gains, m_j times its
        /// term, and what j gains, m_i times its.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn diffusion_four(&self, i: &Four, j: &Four, shrunk: __m256d) -> (__m256d, __m256d) {
            let (mul, sub, splat) = (_mm256_mul_pd, _mm256_sub_pd, _mm256_set1_pd);
            let laplacian = mul(splat(self.sweep.terms.diffusion), shrunk);
            let one = splat(1.0);
            let to_i = mul(sub(mul(i.density, j.inverse_density), one), laplacian);
            let to_j = mul(sub(mul(j.density, i.inverse_density), one), laplacian);
            (mul(j.mass, to_i), mul(i.mass, to_j))
        }

        /// The mirrored velocities of wall places `j`, one vector per
        /// axis.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn mirrored(&self, j: [usize; 4]) -> [__m256d; 2] {
            let (mirrored, walls) = (self.sweep.mirrored, self.sweep.list.fluid());
            std::array::from_fn(|a| {
                let m = |l: usize| {
                    debug_assert!(j[l] - walls < mirrored.len());
                    // SAFETY: as in `momentum_with`.
                    unsafe { mirrored.get_unchecked(j[l] - walls)[a] }
                };
                _mm256_setr_pd(m(0), m(1), m(2), m(3))
            })
        }
    }

    /// Lane l's numbers of the vectors `a` and `b`, [a_l, b_l], for l = 0
    /// to 3: two unpacks and two 128-bit halves, no lane-crossing shuffle.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn by_lane(a: __m256d, b: __m256d) -> [__m128d; 4] {
        let (even, odd) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
        [
            _mm256_castpd256_pd128(even),
            _mm256_castpd256_pd128(odd),
            _mm256_extractf128_pd::<1>(even),
            _mm256_extractf128_pd::<1>(odd),
        ]
    }
}
